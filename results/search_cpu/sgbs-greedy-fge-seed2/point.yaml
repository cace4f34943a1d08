status: done
fingerprint: 6c79c6676bda3f190553190c806dc77412edc1c52e039eb4171c500637033cf6
parameters: 166656
train_seconds: 0
eval_seconds: 3476.112260977
