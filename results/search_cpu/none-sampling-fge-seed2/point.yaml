status: done
fingerprint: 64df3c5055db4bd0f379cb0d47d21db959f72d1c82665cde1b09db5c096d5223
parameters: 166656
train_seconds: 0
eval_seconds: 3496.656609467
