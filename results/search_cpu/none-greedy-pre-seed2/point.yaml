status: done
fingerprint: 2b437c1b3132c5998ac9da3b0ac299e49925fea499ea9ecc850fb6faee3e793b
parameters: 166656
train_seconds: 0
eval_seconds: 907.667026272
