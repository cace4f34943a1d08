# The paper's table "Scalability on larger-scale instances of different VRP variants. All models
# are trained with single-task learning, and the training scale is fixed to 100" (and its
# appendix companion with inference times): POMO and ReLD-STL, with PRE and with CARM, one model
# per variant (CVRP, VRPL, VRPTW, OVRP, OVRPTW, VRPB) trained at N = 100, evaluated on generated
# sets of its own variant at N = 200, 500 and 1000 (the 'large' suite, capacity 50). MTL-KD's
# large-scale sets and their references are not public here, so the table reports mean costs
# until references exist (pass them as stages.eval data/reference pairs).
# Work per point: 5,000 epochs x 20,000 instances = 10^8 training instances at N = 100, then x8
# evaluation of the 16 test sets. Expected wall time on a GPU box (one RTX 4090, as in the paper):
# about 2-3 days per MTPOMO / ReLD point and 4-5 days per MVMoE point (an estimate from ~400-600
# training instances/s at N = 100 on such a card; not measured here: this machine has no GPU and
# nco's LibTorch build is CPU-only, where a point takes months). Run the points on a cluster:
#   nco-sweep --config configs/sweeps/paper_large_scale.yaml --emit slurm slurm/ data.root=data && slurm/submit.sh
name: paper_large_scale
base: ../base/mvmoe_protocol.yaml
axes:
  - model.backbone: [pomo, reld]
  - model.strategy: [pre, carm]
  - env.variants: [[CVRP], [VRPL], [VRPTW], [OVRP], [OVRPTW], [VRPB]]
  - seed: [2023]
point_name: "{model.backbone}-{model.strategy}-{env.variants}-s{seed}"
stages:
  train: true
  eval: {suite: large, seen_only: true}
report:
  row: "{model.backbone}-{model.strategy}"
  baseline: pomo-pre
resources: {cpus_per_task: 16, mem: 64G, time: "7-00:00:00"}
