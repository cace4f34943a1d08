# The paper's table "Comparison of solvers with and without CARM across 16 VRPs (6 seen and 10
# unseen variants)": MTPOMO, MVMoE and ReLD-MTL with their original PRE and with FGE + CARM,
# trained on the six MVMoE training variants, evaluated on the 16 MVMoE N = 100 test sets.
# Paired comparison of every row with its backbone's PRE row: read comparison.csv per backbone
# (the baseline below is MTPOMO's PRE; change it to compare another backbone's rows).
# Work per point: 5,000 epochs x 20,000 instances = 10^8 training instances at N = 100, then x8
# evaluation of the 16 test sets. Expected wall time on a GPU box (one RTX 4090, as in the paper):
# about 2-3 days per MTPOMO / ReLD point and 4-5 days per MVMoE point (an estimate from ~400-600
# training instances/s at N = 100 on such a card; not measured here: this machine has no GPU and
# nco's LibTorch build is CPU-only, where a point takes months). Run the points on a cluster:
#   nco-sweep --config configs/sweeps/paper_mtl_carm.yaml --emit slurm slurm/ data.root=data && slurm/submit.sh
name: paper_mtl_carm
base: ../base/mvmoe_protocol.yaml
axes:
  - model.backbone: [mtpomo, mvmoe, reld]
  - model.strategy: [pre, carm]
  - seed: [2023]
point_name: "{model.backbone}-{model.strategy}-s{seed}"
stages:
  train: true
  eval: {suite: mvmoe100}
report:
  row: "{model.backbone}-{model.strategy}"
  baseline: mtpomo-pre
resources: {cpus_per_task: 16, mem: 32G, time: "7-00:00:00"}
