status: done
fingerprint: c916988150e23cb3eaa80cdb887a290fc8cc57f1c7b9726caeb4f67526f8e38c
parameters: 166656
train_seconds: 0
eval_seconds: 4121.603134757
