# MTPOMO-CARM sized for a 2-core CPU (4m40s measured here): N = 20, a 3-layer d = 64 model, the
# six training variants one per batch, 10 epochs of 2,560 instances, and a validation set of 64
# generated instances per variant after every epoch. Measured: the validation means fall 4-19%
# from epoch 1 to 10 (CVRP 6.80 -> 6.39, OVRP 5.19 -> 4.22, OVRPTW 5.81 -> 5.21).
extends: ../base/mvmoe_protocol.yaml
seed: 1234
run:
  name: cpu_mtpomo_carm
env:
  size: 20
model:
  backbone: mtpomo
  strategy: carm
  embedding_dim: 64
  heads: 4
  encoder_layers: 3
  ff_hidden: 256
train:
  epochs: 10
  instances_per_epoch: 2560
  batch_size: 64
  lr: 1.0e-3
  milestones: [8]
  threads: 2
  log_every: 10
  checkpoint_every: 0
  checkpoint_every_steps: 20
  validate_every: 1
  validation_size: 64
