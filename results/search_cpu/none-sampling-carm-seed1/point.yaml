status: done
fingerprint: da0e2de53564d0ffc0a47853a79007a1f0dafe679d223445e2034d19b4706671
parameters: 171456
train_seconds: 0
eval_seconds: 5262.117727074
