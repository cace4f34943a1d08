seed: 1
run:
  name: cpu_reproduction
  dir: results/cpu_fast_pointer/fastptr-seed1
env:
  protocol: mvmoe
  size: 50
  variants: [CVRP, OVRP, VRPB, VRPL, VRPTW, OVRPTW]
  capacity: 0
  pomo_size: 0
  duration_limit_cap: 2.8
model:
  backbone: mtpomo
  strategy: pre
  attention_mask: ~
  context: ~
  embedding_dim: 64
  heads: 4
  encoder_layers: 3
  ff_hidden: 256
  logit_clipping: 10
  experts: 4
  topk: 2
  norm: ~
  idt: true
  carm_residual: after_projection
  carm_init: default
  task: ~
train:
  epochs: 8
  instances_per_epoch: 2560
  batch_size: 64
  optimizer: adam
  lr: 0.001
  weight_decay: 1e-06
  milestones: [7]
  gamma: 0.1
  grad_clip: ~
  threads: 1
  shards: 0
  saved_activations_mib: 1024
  factored_decoding: true
  fast_attention: true
  fast_encoder: true
  fast_pointer: true
  nproc: 1
  dist_timeout: 120
  variant_sampling: per_batch
  reward_normalization: none
  reward_norm_alpha: 0.25
  reward_grouping: routefinder
  log_every: 10
  checkpoint_every: 0
  checkpoint_every_steps: 20
  validate_every: 4
  validation_size: 64
  validation_variants: []
  validation_files: []
  validation_references: []
  validation_aug: false
data:
  root: /work/shared/data
eval:
  suite: mvmoe50
  aug: 8
  offset: 0
  num: 200
  batch_size: 0
  max_batch_elements: 16777216
  task_elements: 65536
  pomo_size: 0
  seed: 2024
  generated_num: 128
  threads: 1
  decode: greedy
  samples: 16
  temperature: 1
  factored_decoding: false
  fast_attention: false
  improve:
    seconds: 0
    iterations: 0
  search:
    method: none
    beam: 4
    expansion: 4
    iterations: ~
    seconds: 0
    lr: 0.0041
    lambda: ~
  improve:
    method: auto
