# CPU-scale learning curve, 4x: MTPOMO PRE, FGE and CARM trained on 4 times the budget of
# cpu/mtpomo.yaml (its 1x points), everything else the same: 8 epochs of 10240 instances =
# 81920 training instances (1280 Adam steps of batch 64, lr 1e-3, x0.1 for the last epoch),
# seeds 1-3; x8 evaluation of the first 200 instances of each of the 16 published MVMoE N = 50
# test sets. scripts/plot_curve.py draws results/curve.png from the three results directories.
#
#   nco-sweep --config configs/sweeps/cpu/curve_4x.yaml --jobs 2 data.root=data   # scripts/fetch_data.sh data fetches the published sets
#
# Estimated wall time on this 2-core machine with --jobs 2 (two points at a time, one thread
# each): about 2.5 h for the 9 points: 1,280 steps at 1.2-1.3 s (MTPOMO's measured rate) = about
# 1,650 s of training and 300 s of evaluation per point.
name: cpu_mtpomo_4x
dir: results/cpu_mtpomo_4x
base: ../../cpu/reproduction_mvmoe.yaml
set:
  model.backbone: mtpomo
  train.instances_per_epoch: 10240
axes:
  - model.strategy: [pre, fge, carm]
  - seed: [1, 2, 3]
point_name: "{model.strategy}-seed{seed}"
stages:
  train: true
  eval: {suite: mvmoe50, num: 200}
report:
  row: "{model.strategy}"
  replicate: seed
  baseline: pre
resources: {cpus_per_task: 1, mem: 4G, time: "24:00:00"}
