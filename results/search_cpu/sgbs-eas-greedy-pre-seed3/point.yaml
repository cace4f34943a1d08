status: done
fingerprint: 830c7e46c027f27a138d4d426790b6401f89762aed10802d3bd901935af3dc13
parameters: 166656
train_seconds: 0
eval_seconds: 5451.693204306
