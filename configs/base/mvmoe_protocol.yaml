# The MVMoE protocol at the paper's full training settings (MTPOMO, MVMoE, ReLD; spec/mvmoe.md §5,
# the paper's appendix "Training Settings"): N = 100, the six training variants drawn one per
# batch, batch 128, 20,000 instances per epoch, Adam 1e-4 with weight decay 1e-6, the lr divided
# by 10 after epoch 4501, 5000 epochs, no gradient clipping.
seed: 2023
env:
  protocol: mvmoe
  size: 100
  variants: [CVRP, OVRP, VRPB, VRPL, VRPTW, OVRPTW]
train:
  epochs: 5000
  instances_per_epoch: 20000
  batch_size: 128
  optimizer: adam
  lr: 1.0e-4
  weight_decay: 1.0e-6
  milestones: [4501]
  gamma: 0.1
  variant_sampling: per_batch
  log_every: 50
  checkpoint_every: 2500
  checkpoint_every_steps: 500
  validate_every: 50
