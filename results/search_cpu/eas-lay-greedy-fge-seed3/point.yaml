status: done
fingerprint: ab1ee38ad608e85e109d7282d50fdb451fe649db043de001913aca96093d1a2c
parameters: 166656
train_seconds: 0
eval_seconds: 4376.613394022
