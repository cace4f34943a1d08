status: done
fingerprint: 4a8ff4fda8af4a02dec90f387eae3bc44638318edc5cb232ed655d92fbb29d2a
parameters: 166656
train_seconds: 0
eval_seconds: 2833.299479597
