status: done
fingerprint: 061236f129b234ba9b321e5d45d807311de0119dfdc96b4a752ee3fd71966b75
parameters: 171456
train_seconds: 0
eval_seconds: 3085.793745606
