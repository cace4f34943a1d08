status: done
fingerprint: a79d7397d4bb96b6996c171dc30144cdfb69652e59e6efeb38f6967a44f32750
parameters: 166656
train_seconds: 0
eval_seconds: 654.724217666
