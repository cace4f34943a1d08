status: done
fingerprint: 8acff28e17267f6f3017c4fe4d18c3480ba6be706e9ee12ddf9d4107904e785f
parameters: 166656
train_seconds: 0
eval_seconds: 1305.970223697
