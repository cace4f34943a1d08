# The RouteFinder protocol at the paper's full training settings (RF-TE, CaDA; spec/routefinder-cada.md
# §6, the paper's appendix): N = 100, mixed batches over the 16 seen variants, batch 256, 100,000
# instances per epoch, AdamW 3e-4 with weight decay 1e-6 (RouteFinder's code uses Adam:
# train.optimizer=adam), the lr divided by 10 after epochs 270 and 295, 300 epochs, gradient norm
# clipped to 1.
seed: 69420
env:
  protocol: routefinder
  size: 100
  variants: [CVRP, OVRP, VRPB, VRPL, VRPTW, OVRPTW, OVRPB, OVRPL, VRPBL, VRPBTW, VRPLTW, OVRPBL, OVRPBTW, OVRPLTW, VRPBLTW, OVRPBLTW]
train:
  epochs: 300
  instances_per_epoch: 100000
  batch_size: 256
  optimizer: adamw
  lr: 3.0e-4
  weight_decay: 1.0e-6
  milestones: [270, 295]
  gamma: 0.1
  grad_clip: 1.0
  variant_sampling: per_instance
  log_every: 50
  checkpoint_every: 50
  checkpoint_every_steps: 100
  validate_every: 1
