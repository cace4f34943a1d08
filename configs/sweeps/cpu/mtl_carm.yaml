# CPU-sized version of ../paper_mtl_carm.yaml for a 2-core machine: the same axes and stages on the small
# MTPOMO-sized settings of configs/cpu/mtpomo_carm.yaml (N = 20, d = 64, 3 layers, 10 epochs of
# 2,560 instances, Adam 1e-3), evaluated with x8 on the first 100 instances of each MVMoE N = 50
# test set, two seeds. It shows the pipeline and the spread over seeds at a budget where the
# models are far from converged; it does not reproduce the paper's numbers.
# Training takes about 5 minutes a point here (configs/cpu/mtpomo_carm.yaml: 4m40s on 2 threads);
# nco-sweep --dry-run lists the points and their work. Run with --jobs 2 (one thread per point).
name: cpu_mtl_carm
base: ../../cpu/mtpomo_carm.yaml
set: {run.name: cpu}
axes:
  - model.backbone: [mtpomo, mvmoe, reld]
  - model.strategy: [pre, carm]
  - seed: [1, 2]
point_name: "{model.backbone}-{model.strategy}-s{seed}"
stages:
  train: true
  eval: {suite: mvmoe50, num: 100}
report:
  row: "{model.backbone}-{model.strategy}"
  baseline: mtpomo-pre
resources: {cpus_per_task: 1, mem: 4G, time: "01:00:00"}
