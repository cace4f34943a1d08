# The paper's table "Effects of FGE and CARM across 16 VRP variants" (MTPOMO): PRE, PRE + CARM,
# FGE, FGE + CARM; paper: average gap 4.97 %, 4.50 %, 5.05 %, 4.37 % at N = 100. Paired
# comparison of every row with PRE.
# Work per point: 5,000 epochs x 20,000 instances = 10^8 training instances at N = 100, then x8
# evaluation of the 16 test sets. Expected wall time on a GPU box (one RTX 4090, as in the paper):
# about 2-3 days per MTPOMO / ReLD point and 4-5 days per MVMoE point (an estimate from ~400-600
# training instances/s at N = 100 on such a card; not measured here: this machine has no GPU and
# nco's LibTorch build is CPU-only, where a point takes months). Run the points on a cluster:
#   nco-sweep --config configs/sweeps/paper_ablation_fge_carm.yaml --emit slurm slurm/ data.root=data && slurm/submit.sh
name: paper_ablation_fge_carm
base: ../base/mvmoe_protocol.yaml
set:
  model.backbone: mtpomo
axes:
  - model.strategy: [pre, pre_carm, fge, carm]
  - seed: [2023]
point_name: "mtpomo-{model.strategy}-s{seed}"
stages:
  train: true
  eval: {suite: mvmoe100}
report:
  row: "{model.strategy}"
  baseline: pre
resources: {cpus_per_task: 16, mem: 32G, time: "7-00:00:00"}
