status: done
fingerprint: 3e07d3620137710e00bfea06980aa0cf077b3a65a545e4cfb3b08b599a67fe7a
parameters: 171456
train_seconds: 0
eval_seconds: 4879.659846625
