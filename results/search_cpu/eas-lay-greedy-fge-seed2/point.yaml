status: done
fingerprint: 2686d78f019b7c1161cefbd5c97b5b3957878f5134fc57523cd365ccbb87232e
parameters: 166656
train_seconds: 0
eval_seconds: 4431.49294358
