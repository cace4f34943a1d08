status: done
fingerprint: cfacbef60eb28aa4dc1ccd7bdf918ddba155a70a69a7ed97a54105aa9ea3887d
parameters: 166656
train_seconds: 0
eval_seconds: 909.650156683
