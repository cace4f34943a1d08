# CPU-scale reproduction of the paper's RouteFinder-protocol table: RF-TE and CaDA with and without
# CARM, trained on mixed batches of the 16 seen variants and evaluated on all 24 published
# RouteFinder N = 50 test sets (the 8 MB variants are unseen) against their PyVRP solutions.
# RF-TE normalises rewards as RouteFinder does (exponential); CaDA does not.
# Every point: configs/cpu/reproduction_routefinder.yaml (N = 50, 20,480 training instances,
# d = 64), seeds 1-3; x8 evaluation of the first 200 instances of each test set.
#
#   nco-sweep --config configs/sweeps/cpu/routefinder_cada.yaml --jobs 2 data.root=data   # scripts/fetch_data.sh data fetches the published sets
#
# Wall time on this 2-core machine with --jobs 2 (two points at a time, one thread each), measured
# by the campaign (results/cpu_routefinder_cada/provenance.md, beside other work): 1,600-2,500 s of
# training and 900-1,800 s of evaluation (24 test sets) per point, about 6 h for the 12 points.
# (Estimated before it ran, from nco-bench's 1.4 s per step on an idle core: 1.6 h.)
name: cpu_routefinder_cada
dir: results/cpu_routefinder_cada
base: ../../cpu/reproduction_routefinder.yaml
axes:
  - zip:
      model.backbone: [routefinder, cada]
      train.reward_normalization: [exponential, none]
  - model.strategy: [pre, carm]
  - seed: [1, 2, 3]
point_name: "{model.backbone}-{model.strategy}-seed{seed}"
stages:
  train: true
  eval: {suite: routefinder50, num: 200}
report:
  row: "{model.backbone}-{model.strategy}"
  replicate: seed
  baseline: routefinder-pre
resources: {cpus_per_task: 1, mem: 4G, time: "02:00:00"}
