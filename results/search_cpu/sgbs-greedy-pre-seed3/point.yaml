status: done
fingerprint: d4810d46bd47fcef607d88035bb356b84da73468dd1739853c3aede51cbe73a1
parameters: 166656
train_seconds: 0
eval_seconds: 4145.781551967
