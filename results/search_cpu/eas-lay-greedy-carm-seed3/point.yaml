status: done
fingerprint: f9e263babc8edb76f9f9fa285c03290791bcbf09eaaf0b125f3b882195e64f97
parameters: 171456
train_seconds: 0
eval_seconds: 4669.565923451
