status: done
fingerprint: a52df2a932839b4d611f730c3722e3774e9d392b665c17e751fd62e69a2b8baf
parameters: 166656
train_seconds: 0
eval_seconds: 4133.050738849
