# The budget of the CPU-scale reproduction (configs/sweeps/cpu/, results/README.md) on the
# RouteFinder protocol: RF-TE and CaDA, with and without CARM, all at these settings. N = 50; a
# 3-layer d = 64 encoder (4 heads; the SwiGLU FFN at 256, the width RouteFinder's own block derives
# for d = 64); mixed batches over the 16 seen variants; 8 epochs of 2,560 instances = 20,480
# training instances (320 AdamW steps of batch 64, lr 1e-3, x0.1 for the last epoch, gradient norm
# clipped to 1); a validation on 32 generated instances of each of the 24 variants (the 8 unseen
# MB ones included) after epochs 4 and 8. One thread per point.
extends: ../base/routefinder_protocol.yaml
run:
  name: cpu_reproduction_rf
env:
  size: 50
model:
  embedding_dim: 64
  heads: 4
  encoder_layers: 3
  ff_hidden: 256
train:
  epochs: 8
  instances_per_epoch: 2560
  batch_size: 64
  lr: 1.0e-3
  milestones: [7]
  threads: 1
  # The campaign's points trained with the official decoder and encoder arithmetic, the default
  # until 2026-12-24; it keeps it, so every point of a table has one arithmetic (results/
  # cpu_fast_training/, cpu_fast_encoder/ and cpu_fast_pointer/ compare them at the same seeds).
  fast_attention: false
  fast_encoder: false
  fast_pointer: false
  log_every: 10
  checkpoint_every: 0
  checkpoint_every_steps: 20
  validate_every: 4
  validation_size: 32
  validation_variants: all
eval:
  threads: 1
