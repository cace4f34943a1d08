status: done
fingerprint: 9e0ef16fd62337848f389df4de611e449d345d4b81f85e2ccee209c59db07a65
parameters: 171456
train_seconds: 0
eval_seconds: 5338.634055887
