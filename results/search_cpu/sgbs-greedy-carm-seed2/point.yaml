status: done
fingerprint: c64e9da85e1ab0d04cc422d78c8886d6fe2556c9f632bfca1bcc62dd4d23263f
parameters: 171456
train_seconds: 0
eval_seconds: 3598.796336201
