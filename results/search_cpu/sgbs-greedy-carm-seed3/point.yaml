status: done
fingerprint: ca7e545267c549e1cfc443d6bb6f840ff19f519949b462707eefd0503cef1544
parameters: 171456
train_seconds: 0
eval_seconds: 3723.520327447
