status: done
fingerprint: 2ef4ae40f700ce6403bcfa9523fd1063cdb7d9f06612543b720d0a37671a1cfa
parameters: 166656
train_seconds: 0
eval_seconds: 344.178133154
