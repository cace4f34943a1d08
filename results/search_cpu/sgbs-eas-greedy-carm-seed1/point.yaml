status: done
fingerprint: 62ce60d28b8f7faeb2f937ed92c222b93f5d44af4fe5045b8fe9360f268a2744
parameters: 171456
train_seconds: 0
eval_seconds: 2758.120871669
