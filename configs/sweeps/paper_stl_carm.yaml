# The paper's table "Comparison of POMO and ReLD-STL with and without the CARM on various VRPs":
# single-task models, one per variant (CVRP, OVRP, VRPB, VRPTW, VRPL, OVRPTW) and per strategy,
# each evaluated on its own variant's N = 100 test set (stages.eval.seen_only); a row gathers the
# six single-task models of one method.
# Work per point: 5,000 epochs x 20,000 instances = 10^8 training instances at N = 100, then x8
# evaluation of the 16 test sets. Expected wall time on a GPU box (one RTX 4090, as in the paper):
# about 2-3 days per MTPOMO / ReLD point and 4-5 days per MVMoE point (an estimate from ~400-600
# training instances/s at N = 100 on such a card; not measured here: this machine has no GPU and
# nco's LibTorch build is CPU-only, where a point takes months). Run the points on a cluster:
#   nco-sweep --config configs/sweeps/paper_stl_carm.yaml --emit slurm slurm/ data.root=data && slurm/submit.sh
name: paper_stl_carm
base: ../base/mvmoe_protocol.yaml
axes:
  - model.backbone: [pomo, reld]
  - model.strategy: [pre, carm]
  - env.variants: [[CVRP], [OVRP], [VRPB], [VRPTW], [VRPL], [OVRPTW]]
  - seed: [2023]
point_name: "{model.backbone}-{model.strategy}-{env.variants}-s{seed}"
stages:
  train: true
  eval: {suite: mvmoe100, seen_only: true}
report:
  row: "{model.backbone}-{model.strategy}"
  baseline: pomo-pre
resources: {cpus_per_task: 16, mem: 32G, time: "7-00:00:00"}
