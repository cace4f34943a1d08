# RF-TE with CARM sized for a 2-core CPU: N = 20, a 3-layer d = 64 model, mixed batches over the 16
# seen RouteFinder variants, 8 epochs of 1,920 instances, validation on 32 generated instances of
# every variant (the 8 unseen MB ones included) after every epoch. Measured here: 3m00s, 0.34 GiB;
# validation means epoch 1 -> 8: CVRP 8.39 -> 6.33, OVRP 6.73 -> 4.34, VRPTW 10.73 -> 9.78, and the
# unseen VRPMB 8.55 -> 6.04, OVRPMBLTW 7.38 -> 6.15 (measured with a SwiGLU width of 128; since
# 2026-12-19 it is 256, the width RouteFinder's own block derives for d = 64, so that a PRE model
# of this config exports to the official class with nco-import --to official).
extends: ../base/routefinder_protocol.yaml
seed: 1234
run:
  name: cpu_routefinder_carm
env:
  size: 20
model:
  backbone: routefinder
  strategy: carm
  embedding_dim: 64
  heads: 4
  encoder_layers: 3
  ff_hidden: 256
train:
  epochs: 8
  instances_per_epoch: 1920
  batch_size: 64
  lr: 1.0e-3
  milestones: [6]
  reward_normalization: exponential
  threads: 2
  log_every: 10
  checkpoint_every: 0
  checkpoint_every_steps: 20
  validate_every: 1
  validation_size: 32
  validation_variants: all
