status: done
fingerprint: 805ac35e622b8bac1d62fcc10803759f30a7edd75b7fdb9ddf196af33ef8bab1
parameters: 171456
train_seconds: 0
eval_seconds: 367.805387694
