status: done
fingerprint: ad867648f92a1c29e6f0f01f3bd60998f28fb929cfcc65df4fe828d841791439
parameters: 166656
train_seconds: 0
eval_seconds: 669.942561154
