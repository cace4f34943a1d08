status: done
fingerprint: e6e9f90de2449a585fbeea4a1cb75a5ac6af62b30d183b66cf4813f3e0443d93
parameters: 166656
train_seconds: 0
eval_seconds: 5368.27945215
