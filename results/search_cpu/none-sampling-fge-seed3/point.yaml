status: done
fingerprint: 29eb6c0a7dd4f284828da0913355538632dd4aeede5bad4889dc25fefbe06f19
parameters: 166656
train_seconds: 0
eval_seconds: 3392.952338038
