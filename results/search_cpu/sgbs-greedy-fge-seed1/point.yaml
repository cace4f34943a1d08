status: done
fingerprint: 35adef6ecea98a941d72166792f989dc8b598ee87e93241e1b7192528433c1dc
parameters: 166656
train_seconds: 0
eval_seconds: 3471.342310449
