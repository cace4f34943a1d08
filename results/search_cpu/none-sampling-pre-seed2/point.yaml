status: done
fingerprint: 9786c5275ad0ec5dca7535f6706b89caf1d3a229415a6e376e3f5614532839c4
parameters: 166656
train_seconds: 0
eval_seconds: 2839.707902226
