status: done
fingerprint: 704ce410c2a97cc674653f253c19ef56fc86a68aceb211611a8ebef4d29d03bb
parameters: 166656
train_seconds: 0
eval_seconds: 3559.6589779
