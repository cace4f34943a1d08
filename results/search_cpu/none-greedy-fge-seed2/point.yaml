status: done
fingerprint: d3070117b64f0b1b7d14df6d3fe352e89215d3718b991e6446e6301cc7f02272
parameters: 166656
train_seconds: 0
eval_seconds: 339.100381836
