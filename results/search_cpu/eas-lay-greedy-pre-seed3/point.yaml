status: done
fingerprint: 86f2d6d15179097bb4debf65bf0423bb2e19618e292fc05df8a6a064e36ed353
parameters: 166656
train_seconds: 0
eval_seconds: 3997.065113061
