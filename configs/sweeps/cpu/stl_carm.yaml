# CPU-scale reproduction of the paper's single-task table (POMO and ReLD-STL with and without CARM)
# on two of its variants, CVRP and VRPTW: each point trains one model on one variant and is
# evaluated on that variant only. ReLD-STL is the ReLD architecture trained on one task.
# Every point: configs/cpu/reproduction_mvmoe.yaml (N = 50, 20,480 training instances, d = 64),
# seeds 1-3; x8 evaluation of the first 200 instances of the published N = 50 test set of its
# variant.
#
#   nco-sweep --config configs/sweeps/cpu/stl_carm.yaml --jobs 2 data.root=data   # scripts/fetch_data.sh data fetches the published sets
#
# Estimated wall time on this 2-core machine with --jobs 2 (two points at a time, one thread
# each): about 1.9 h for the 24 points: 1.7 s per training step for POMO and ReLD at the campaign
# settings (nco-bench train, 1 thread, 2026-12-19), so about 550 s of training per point, and
# under a minute of evaluation (one test set).
name: cpu_stl_carm
dir: results/cpu_stl_carm
base: ../../cpu/reproduction_mvmoe.yaml
axes:
  - model.backbone: [pomo, reld]
  - model.strategy: [pre, carm]
  - env.variants: [[CVRP], [VRPTW]]
  - seed: [1, 2, 3]
point_name: "{model.backbone}-{model.strategy}-{env.variants}-seed{seed}"
stages:
  train: true
  eval: {suite: mvmoe50, num: 200, seen_only: true}
report:
  row: "{model.backbone}-{model.strategy}"
  replicate: seed
  baseline: pomo-pre
resources: {cpus_per_task: 1, mem: 4G, time: "02:00:00"}
