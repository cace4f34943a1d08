# The paper's appendix table "Generalization performance of ReLD-MTL integrated with different
# components (FGE, CARM w/o IDT, and CARM) evaluated on 10 unseen VRP variants": ReLD-MTL with FGE,
# with FGE + CARM without its identity mapping, and with FGE + CARM (paper: 4.98 %, 4.85 %, 4.83 %
# average over the unseen variants). Paired comparison with FGE.
# Work per point: 5,000 epochs x 20,000 instances = 10^8 training instances at N = 100, then x8
# evaluation of the 16 test sets. Expected wall time on a GPU box (one RTX 4090, as in the paper):
# about 2-3 days per MTPOMO / ReLD point and 4-5 days per MVMoE point (an estimate from ~400-600
# training instances/s at N = 100 on such a card; not measured here: this machine has no GPU and
# nco's LibTorch build is CPU-only, where a point takes months). Run the points on a cluster:
#   nco-sweep --config configs/sweeps/paper_reld_idt.yaml --emit slurm slurm/ data.root=data && slurm/submit.sh
name: paper_reld_idt
base: ../base/mvmoe_protocol.yaml
set:
  model.backbone: reld
axes:
  - zip:
      model.strategy: [fge, carm, carm]
      model.idt: [true, false, true]
  - seed: [2023]
point_name: "reld-{model.strategy}-idt{model.idt}-s{seed}"
stages:
  train: true
  eval: {suite: mvmoe100}
report:
  row: "{model.strategy}-idt{model.idt}"
  baseline: fge-idttrue
resources: {cpus_per_task: 16, mem: 32G, time: "7-00:00:00"}
