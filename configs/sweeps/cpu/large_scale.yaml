# CPU-sized version of ../paper_large_scale.yaml for a 2-core machine: single-task POMO and
# ReLD-STL with PRE and CARM on CVRP and VRPL (the settings of configs/cpu/mtpomo_carm.yaml,
# trained at N = 20), evaluated without augmentation on 4 generated instances of their own variant
# at N = 200, 500 and 1000 (the 'large' suite; mean costs, no references). 8 points; most of the
# time is the N = 1000 decoding.
# Training takes about 5 minutes a point here (configs/cpu/mtpomo_carm.yaml: 4m40s on 2 threads);
# nco-sweep --dry-run lists the points and their work. Run with --jobs 2 (one thread per point).
name: cpu_large_scale
base: ../../cpu/mtpomo_carm.yaml
set: {run.name: cpu}
axes:
  - model.backbone: [pomo, reld]
  - model.strategy: [pre, carm]
  - env.variants: [[CVRP], [VRPL]]
  - seed: [1]
point_name: "{model.backbone}-{model.strategy}-{env.variants}-s{seed}"
stages:
  train: true
  eval: {suite: large, seen_only: true, num: 4, aug: 1}
report:
  row: "{model.backbone}-{model.strategy}"
  baseline: pomo-pre
resources: {cpus_per_task: 1, mem: 4G, time: "02:00:00"}
