# The paper's table "Comparison of RF and CaDA with and without the CARM module across 24 VRPs
# (16 seen and 8 unseen variants)": RF-TE and CaDA with PRE and with FGE + CARM on the RouteFinder
# protocol (mixed batches over the 16 non-MB variants, 300 epochs of 100,000 instances at N = 100,
# RouteFinder's reward normalisation for RF-TE), evaluated on the 24 RouteFinder N = 100 test sets
# (the 8 MB variants unseen). The test sets come from data.root/routefinder (scripts/fetch_data.sh).
# Work per point: 3 x 10^7 training instances. Expected wall time on a GPU box (one RTX 4090):
# about 1-2 days per point (an estimate from ~300-500 training instances/s at N = 100 with
# batch 256; not measured here: no GPU, and nco's LibTorch build is CPU-only).
name: paper_routefinder_cada
base: ../base/routefinder_protocol.yaml
axes:
  - zip:
      model.backbone: [routefinder, cada]
      train.reward_normalization: [exponential, none]
  - model.strategy: [pre, carm]
  - seed: [2024]
point_name: "{model.backbone}-{model.strategy}-s{seed}"
stages:
  train: true
  eval: {suite: routefinder100}
report:
  row: "{model.backbone}-{model.strategy}"
  baseline: routefinder-pre
resources: {cpus_per_task: 16, mem: 48G, time: "7-00:00:00"}
