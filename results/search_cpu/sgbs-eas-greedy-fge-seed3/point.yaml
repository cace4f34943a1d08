status: done
fingerprint: 554ba2b6b684c4595773babcbb4f5165acf997ac6294c80464ef6e7b61be5bd8
parameters: 166656
train_seconds: 0
eval_seconds: 2652.371421423
