# A tiny run for tests and a first try: a small MTPOMO-CARM on N=10, a few seconds on 2 cores.
seed: 7
run:
  name: smoke
env:
  protocol: mvmoe
  size: 10
  capacity: 20
  variants: [CVRP, OVRP, VRPB, VRPL, VRPTW, OVRPTW]
model:
  backbone: mtpomo
  strategy: carm
  embedding_dim: 16
  heads: 2
  encoder_layers: 1
  ff_hidden: 32
train:
  epochs: 3
  instances_per_epoch: 64
  batch_size: 16
  lr: 1.0e-3
  threads: 2
  log_every: 2
  validation_size: 8
