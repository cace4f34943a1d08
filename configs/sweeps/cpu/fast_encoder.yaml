# train.fast_encoder at the same seeds and budget as results/cpu_fast_training/: does training the
# encoders' self-attention through the fused kernels too (forward and backward; instance norm's
# outputs laid out for one product per linear map; the same gradients to float round-off) train
# models as good as the glimpse-only fused path (train.fast_attention, the default) and the official
# arithmetic? (Answer: yes, within the seed spread; it is the default since 2026-12-24.) MTPOMO PRE, configs/cpu/reproduction_mvmoe.yaml (N = 50, 20,480 training instances,
# d = 64: four heads of 16, as the kernels need), seeds 1-3, x8 evaluation of the first 200 instances
# of each of the 16 MVMoE N = 50 test sets. The two arms it is compared with are cpu_fast_training's
# points (fastfalse-seed*, fasttrue-seed*), same seeds, same instances: results/cpu_fast_encoder/README.md.
#
#   NCO_SWEEPS=fast_encoder scripts/campaign.sh run COMMIT
#   nco-sweep --config configs/sweeps/cpu/fast_encoder.yaml --jobs 2 data.root=data
#
# Estimated wall time: about 1 h for the 3 points with --jobs 2 on idle cores (training 420-870 s
# each, evaluation 250-760 s, as cpu_fast_training's).
name: cpu_fast_encoder
dir: results/cpu_fast_encoder
base: ../../cpu/reproduction_mvmoe.yaml
set:
  model.backbone: mtpomo
  model.strategy: pre
  train.fast_attention: true   # the reproduction's base pins the official arithmetic
  train.fast_encoder: true     # (and this, false)
axes:
  - seed: [1, 2, 3]
point_name: "fastenc-seed{seed}"
stages:
  train: true
  eval: {suite: mvmoe50, num: 200}
report:
  row: "fastenc"
  replicate: seed
resources: {cpus_per_task: 1, mem: 4G, time: "02:00:00"}
