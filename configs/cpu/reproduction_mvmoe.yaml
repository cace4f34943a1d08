# The budget of the CPU-scale reproduction (configs/sweeps/cpu/, results/README.md) on the MVMoE
# protocol: every backbone and strategy of a table trains with exactly these settings, so a table
# compares mechanisms, not tuning. N = 50; a 3-layer d = 64 encoder (4 heads, FFN 256); the six
# training variants one per batch; 8 epochs of 2,560 instances = 20,480 training instances
# (320 Adam steps of batch 64, lr 1e-3, x0.1 for the last epoch); a validation on 64 generated
# instances per training variant after epochs 4 and 8. One thread per point: a sweep runs two
# points at once on a 2-core machine. The sweep files set the backbone, strategy and seed.
extends: ../base/mvmoe_protocol.yaml
run:
  name: cpu_reproduction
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
  validation_size: 64
eval:
  threads: 1
