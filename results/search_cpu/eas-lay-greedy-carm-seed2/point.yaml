status: done
fingerprint: bbd7df44163e37f24b0f8320aceddbda1a99ddae5a6a54effa2e06a60b5aa023
parameters: 171456
train_seconds: 0
eval_seconds: 4893.831512942
