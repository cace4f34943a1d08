status: done
fingerprint: 5db877ded6a843d650514fadd471bd2c6bc6a3f1a3ee997a1f58d18342aa33de
parameters: 171456
train_seconds: 0
eval_seconds: 373.698394737
