# CPU-scale reproduction, ReLD-MTL: the paper's "with vs without CARM across 16 VRPs"
# (reld column) with FGE alone beside them, and the state-embedding analysis on every model.
# Every point: configs/cpu/reproduction_mvmoe.yaml (N = 50, 20,480 training instances, d = 64, the
# same settings as cpu/mtpomo.yaml), seeds 1-3; x8 evaluation of the first 200 instances of each of
# the 16 published MVMoE N = 50 test sets; nco-analyze on 100 instances each.
#
#   nco-sweep --config configs/sweeps/cpu/reld.yaml --jobs 2 data.root=data   # scripts/fetch_data.sh data fetches the published sets
#
# Estimated wall time on this 2-core machine with --jobs 2 (two points at a time, one thread
# each): about 1.3 h for the 9 points: 1.7 s per training step (nco-bench train, 1 thread,
# 2026-12-19), so about 550 s of training, plus about 350 s of evaluation and 80 s of analysis per
# point.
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
