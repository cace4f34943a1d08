# MVMoE-4E with CARM sized for a 2-core CPU: N = 20, a 2-layer d = 64 MoE model (4 experts, top 2),
# the six training variants one per batch, 8 epochs of 1,920 instances, validation on 64 generated
# instances per variant after every epoch. Measured here: 4m18s, 0.42 GiB; validation means epoch
# 1 -> 8: CVRP 7.07 -> 6.55, OVRP 5.21 -> 4.52, VRPB 6.22 -> 5.45, VRPTW 9.06 -> 8.37.
extends: ../base/mvmoe_protocol.yaml
seed: 1234
run:
  name: cpu_mvmoe_carm
env:
  size: 20
model:
  backbone: mvmoe
  strategy: carm
  embedding_dim: 64
  heads: 4
  encoder_layers: 2
  ff_hidden: 128
train:
  epochs: 8
  instances_per_epoch: 1920
  batch_size: 64
  lr: 1.0e-3
  milestones: [6]
  threads: 2
  log_every: 10
  checkpoint_every: 0
  checkpoint_every_steps: 20
  validate_every: 1
  validation_size: 64
