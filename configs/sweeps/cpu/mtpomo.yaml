# CPU-scale reproduction, MTPOMO: one sweep for the paper's tables that vary only MTPOMO's decoder
# query, so that the rows they share are the same trained models:
#   "with vs without CARM across 16 VRPs" (MTPOMO column): pre, carm
#   "effects of FGE and CARM": pre, pre_carm, fge, carm (= FGE + CARM)
#   "CARM vs standard linear projections": fge, fge_prelinear, fge_postlinear, carm (Params column)
#   the learning curve's 1x points (curve_4x.yaml and curve_16x.yaml hold 4x and 16x)
# Every point: configs/cpu/reproduction_mvmoe.yaml (N = 50, 20,480 training instances, d = 64),
# seeds 1-3; x8 evaluation of the first 200 instances of each of the 16 published MVMoE N = 50
# test sets; nco-analyze's similarity summary and hidden-customer shares on 100 instances each.
#
#   nco-sweep --config configs/sweeps/cpu/mtpomo.yaml --jobs 2 data.root=data   # scripts/fetch_data.sh data fetches the published sets
#   scripts/campaign.sh run COMMIT       # the whole campaign with one commit's binaries
#
# Estimated wall time on this 2-core machine with --jobs 2 (two points at a time, one thread
# each): about 2.0 h for the 18 points: a point trains in 420-870 s (1.2-1.3 s per step at 1
# thread; 866-1379 s while builds shared the machine), evaluates in 250-760 s and analyses in 80 s
# (measured on its first four points).
name: cpu_mtpomo
dir: results/cpu_mtpomo
base: ../../cpu/reproduction_mvmoe.yaml
set:
  model.backbone: mtpomo
axes:
  - model.strategy: [pre, fge, carm, pre_carm, fge_prelinear, fge_postlinear]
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
