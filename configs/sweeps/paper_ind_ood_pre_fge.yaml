# The paper's tables "Optimality gap comparison of different state embedding generation strategies
# on 6 seen VRP variants" and "Zero-shot generalization ... on 10 unseen VRP variants": MTPOMO,
# MVMoE and ReLD-MTL, each with PRE and FGE, trained on the six MVMoE training variants at the
# paper's settings and evaluated on the 16 MVMoE N = 100 test sets (x8, multi-start greedy).
# The public copies lack the N = 100 instance files of the 8 TW variants; those columns are
# skipped (with a warning) until the files are in data.root.
# Work per point: 5,000 epochs x 20,000 instances = 10^8 training instances at N = 100, then x8
# evaluation of the 16 test sets. Expected wall time on a GPU box (one RTX 4090, as in the paper):
# about 2-3 days per MTPOMO / ReLD point and 4-5 days per MVMoE point (an estimate from ~400-600
# training instances/s at N = 100 on such a card; not measured here: this machine has no GPU and
# nco's LibTorch build is CPU-only, where a point takes months). Run the points on a cluster:
#   nco-sweep --config configs/sweeps/paper_ind_ood_pre_fge.yaml --emit slurm slurm/ data.root=data && slurm/submit.sh
# One seed, as the paper; add seeds to the axis for mean ± std (x3 the time for three).
name: paper_ind_ood_pre_fge
base: ../base/mvmoe_protocol.yaml
axes:
  - model.backbone: [mtpomo, mvmoe, reld]
  - model.strategy: [pre, fge]
  - seed: [2023]
point_name: "{model.backbone}-{model.strategy}-s{seed}"
stages:
  train: true
  eval: {suite: mvmoe100}
  # The paper's appendix "Comparison of Gaussian Similarity": heatmaps of PRE vs FGE (ReLD-MTL
  # there, every backbone here), with the summary over 200 instances per test set.
  analyze: {suite: mvmoe100, num: 200}
report:
  row: "{model.backbone}-{model.strategy}"
resources: {cpus_per_task: 16, mem: 32G, time: "7-00:00:00"}
