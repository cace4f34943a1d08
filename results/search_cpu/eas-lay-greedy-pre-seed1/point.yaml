status: done
fingerprint: 7140f578489c327d9a10934fbd82d031e392b55720c8255be3fb19e60c1ded90
parameters: 166656
train_seconds: 0
eval_seconds: 5036.797647926
