# train.fast_pointer at the same seeds and budget as results/cpu_fast_encoder/: does training the
# decoder's pointer through nco's fused kernel too (scores, tanh and softmax in one pass per block
# of rows, kept for the backward, whose score gradient needs no exponential; the same gradients to
# float round-off, other bits) train models as good as today's default (train.fast_attention +
# train.fast_encoder)? MTPOMO PRE, configs/cpu/reproduction_mvmoe.yaml (N = 50, 20,480 training
# instances, d = 64: four heads of 16), seeds 1-3, x8 evaluation of the first 200 instances of each
# of the 16 MVMoE N = 50 test sets. The arms it is compared with are cpu_fast_encoder's points
# (fastenc-seed*: the path it adds to) and cpu_fast_training's (fastfalse-seed*: the official
# arithmetic), same seeds, same instances: results/cpu_fast_pointer/README.md.
#
#   nco-sweep --config configs/sweeps/cpu/fast_pointer.yaml --jobs 2 data.root=data
#
# Estimated wall time: about 1 h for the 3 points with --jobs 2 on idle cores (as cpu_fast_encoder's).
name: cpu_fast_pointer
dir: results/cpu_fast_pointer
base: ../../cpu/reproduction_mvmoe.yaml
set:
  model.backbone: mtpomo
  model.strategy: pre
  train.fast_attention: true   # the reproduction's base pins the official arithmetic
  train.fast_encoder: true
  train.fast_pointer: true     # (and this, false)
axes:
  - seed: [1, 2, 3]
point_name: "fastptr-seed{seed}"
stages:
  train: true
  eval: {suite: mvmoe50, num: 200}
report:
  row: "fastptr"
  replicate: seed
resources: {cpus_per_task: 1, mem: 4G, time: "02:00:00"}
