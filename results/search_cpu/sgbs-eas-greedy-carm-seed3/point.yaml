status: done
fingerprint: 2ac8e6307b07319d5e54cac69be598a8ac34be0b34a8c41bd0bcd1ea792c5173
parameters: 171456
train_seconds: 0
eval_seconds: 939.063985161
