# CPU-scale reproduction of the paper's MTPOMO ablation (its table "Effects of FGE and CARM across
# 16 VRP variants": PRE 4.97 %, FGE 5.05 %, FGE+CARM 4.37 % average gap at N = 100, GPU scale).
#
# MTPOMO with PRE, FGE and CARM, 3 seeds each, every strategy with the same budget and the same
# hyper-parameters (nothing tuned per strategy): N = 50, a 3-layer d = 64 model, the six MVMoE
# training variants one per batch, 8 epochs of 2,560 instances (320 steps of 64), Adam 1e-3, lr x0.1
# for the last epoch. Each model is evaluated with x8 augmentation on the first 200 instances of
# each of the 16 published MVMoE N = 50 test sets against the official references.
#
#   nco-sweep --config configs/sweeps/cpu/mtpomo_pre_fge_carm.yaml --jobs 2 data.root=data
#
# Wall time on this 2-core machine with --jobs 2 (one thread per point): see
# results/cpu_mtpomo_pre_fge_carm/README.md. Restartable: run the same command again after a stop.
name: cpu_mtpomo_pre_fge_carm
dir: results/cpu_mtpomo_pre_fge_carm
base: ../../cpu/mtpomo_carm.yaml
set:
  run.name: cpu_mtpomo
  env.size: 50
  train:
    epochs: 8
    instances_per_epoch: 2560
    milestones: [7]
    validate_every: 4
    checkpoint_every_steps: 20
axes:
  - model.strategy: [pre, fge, carm]
  - seed: [1, 2, 3]
point_name: "{model.strategy}-seed{seed}"
stages:
  train: true
  eval:
    suite: mvmoe50
    num: 200
  # nco-analyze on each model (its settings are not part of the point: adding or changing this
  # reruns the analysis alone): similarity summary + heatmap, hidden-customer shares.
  analyze:
    suite: mvmoe50
    num: 100
report:
  row: "{model.strategy}"
  replicate: seed
  baseline: pre
resources:
  cpus_per_task: 1
  mem: 4G
  time: "01:00:00"
