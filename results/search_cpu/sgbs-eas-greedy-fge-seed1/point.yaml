status: done
fingerprint: 78256cb8f240012bfe1582b3cbcfe8e632399c16bd2993b9fbbc46bc92a0936e
parameters: 166656
train_seconds: 0
eval_seconds: 2032.506462
