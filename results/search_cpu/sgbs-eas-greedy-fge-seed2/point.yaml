status: done
fingerprint: 74ddd549630396b26fc66295cea3348a4dfbe68bbedbd8484de2819daa60421f
parameters: 166656
train_seconds: 0
eval_seconds: 2064.883501619
