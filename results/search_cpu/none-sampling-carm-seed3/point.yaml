status: done
fingerprint: 660aa7de2c0dd0698bf783de6823c94cd620f586183b76b8f57b6afd668f7685
parameters: 171456
train_seconds: 0
eval_seconds: 3753.074530242
