status: done
fingerprint: 005b8f15197b3589e929fb443bba2f203cde6dfd3566f80f801337998ac9eb5c
parameters: 166656
train_seconds: 0
eval_seconds: 2927.943169011
