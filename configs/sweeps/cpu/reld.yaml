# CPU-scale reproduction, ReLD-MTL: the paper's "with vs without CARM across 16 VRPs"
# (reld column) with FGE alone beside them, and the state-embedding analysis on every model.
# Every point: configs/cpu/reproduction_mvmoe.yaml (N = 50, 20,480 training instances, d = 64, the
# same settings as cpu/mtpomo.yaml), seeds 1-3; x8 evaluation of the first 200 instances of each of
# the 16 published MVMoE N = 50 test sets; nco-analyze on 100 instances each.
#
#   nco-sweep --config configs/sweeps/cpu/reld.yaml --jobs 2 data.root=../shared/data
#
# Estimated wall time: see results/README.md (measured on the first points).
name: cpu_reld
dir: results/cpu_reld
base: ../../cpu/reproduction_mvmoe.yaml
set:
  model.backbone: reld
axes:
  - model.strategy: [pre, fge, carm]
  - seed: [1, 2, 3]
point_name: "{model.strategy}-seed{seed}"
stages:
  train: true
  eval: {suite: mvmoe50, num: 200}
  analyze: {suite: mvmoe50, num: 100}
report:
  row: "{model.strategy}"
  replicate: seed
  baseline: pre
resources: {cpus_per_task: 1, mem: 4G, time: "02:00:00"}
