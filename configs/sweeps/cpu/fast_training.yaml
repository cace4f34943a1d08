# train.fast_attention against the official decoder arithmetic, same seeds and budget: does
# training through the glimpse's fused kernels (its backward always, its forward where a step keeps
# no weights; the same gradients to float round-off) train models as good as the official path?
# MTPOMO PRE, configs/cpu/reproduction_mvmoe.yaml (N = 50, 20,480 training instances, d = 64), seeds
# 1-3, x8 evaluation of the first 200 instances of each of the 16 MVMoE N = 50 test sets: the
# reproduction's MTPOMO budget. The official points are also a check across commits: their
# weights digests must equal results/cpu_mtpomo/pre-seed{1,2,3}'s.
#
#   NCO_SWEEPS=fast_training scripts/campaign.sh run COMMIT
#   nco-sweep --config configs/sweeps/cpu/fast_training.yaml --jobs 2 data.root=data
#
# Estimated wall time with --jobs 2: about 2.5 h for the 6 points (the MTPOMO reproduction's
# points: training 420-870 s each on an idle core, evaluation 250-760 s).
name: cpu_fast_training
dir: results/cpu_fast_training
base: ../../cpu/reproduction_mvmoe.yaml
set:
  model.backbone: mtpomo
  model.strategy: pre
axes:
  - train.fast_attention: [false, true]
  - seed: [1, 2, 3]
point_name: "fast{train.fast_attention}-seed{seed}"
stages:
  train: true
  eval: {suite: mvmoe50, num: 200}
report:
  row: "fast{train.fast_attention}"
  replicate: seed
  baseline: fastfalse
resources: {cpus_per_task: 1, mem: 4G, time: "02:00:00"}
