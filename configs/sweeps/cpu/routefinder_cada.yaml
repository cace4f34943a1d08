# CPU-sized version of ../paper_routefinder_cada.yaml for a 2-core machine: RF-TE and CaDA with PRE
# and FGE + CARM on the settings of configs/cpu/routefinder_carm.yaml (N = 20, mixed batches), two
# seeds, evaluated on 64 generated instances of each of the 24 RouteFinder variants at N = 50 (the
# 'routefinder50-generated' suite: the published RouteFinder test sets are not on this machine, so
# the table reports mean costs, not gaps). It shows the pipeline, not the paper's numbers.
# Training takes about 5 minutes a point here (configs/cpu/mtpomo_carm.yaml: 4m40s on 2 threads);
# nco-sweep --dry-run lists the points and their work. Run with --jobs 2 (one thread per point).
name: cpu_routefinder_cada
base: ../../cpu/routefinder_carm.yaml
set: {run.name: cpu, eval.generated_num: 64}
axes:
  - zip:
      model.backbone: [routefinder, cada]
      train.reward_normalization: [exponential, none]
  - model.strategy: [pre, carm]
  - seed: [1, 2]
point_name: "{model.backbone}-{model.strategy}-s{seed}"
stages:
  train: true
  eval: {suite: routefinder50-generated}
report:
  row: "{model.backbone}-{model.strategy}"
  baseline: routefinder-pre
resources: {cpus_per_task: 1, mem: 4G, time: "01:00:00"}
