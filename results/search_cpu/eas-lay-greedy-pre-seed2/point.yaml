status: done
fingerprint: b8d25ef5d166836e49eeb84afd3cd154e6c799974c711508a86845707db606fc
parameters: 166656
train_seconds: 0
eval_seconds: 4933.013785653
