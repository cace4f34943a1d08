# Test-time search on the CPU reproduction's MTPOMO models: does the decoder-query strategy still
# matter under strong search? Eval-only: every point evaluates one committed model of
# results/cpu_mtpomo/ (PRE, FGE, CARM, seeds 1-3) with one method, x8, on the first 100 instances
# of each of the 16 published MVMoE N = 50 test sets:
#   greedy x8; sampling (7 sampled x8 rollouts); SGBS (beta = gamma = 4); EAS-Lay (6 iterations);
#   SGBS+EAS (1 loop).
# The budget is one fixed time per instance, about ten greedy x8 decodings: measured here (8 VRPTW50
# instances, one core shared with the training campaign) greedy x8 takes 0.082 s per instance,
# sampling x7 0.81, SGBS 0.75, EAS-Lay x6 0.80 and one SGBS+EAS loop 0.82. It is fixed as counts
# (samples, iterations, loops), not seconds, so that every point's result is deterministic whatever
# else the machine runs; each point's s_per_instance records the time it took.
#
#   NCO_SWEEPS=search_mtpomo scripts/campaign.sh run COMMIT     # with one commit's binaries
#   nco-sweep --config configs/sweeps/cpu/search_mtpomo.yaml --jobs 2 data.root=data
#   scripts/search_summary.py results/search_cpu --plot results/search_cpu/gap_vs_time.png
#
# Estimated wall time with --jobs 2: about 7 hours here while other work shares the machine (the
# 45 points' 1600 instances at the times above).
name: search_cpu
dir: results/search_cpu
base: ../../cpu/reproduction_mvmoe.yaml
set:
  model.backbone: mtpomo
  eval.seed: 2024
  eval.search.beam: 4
  eval.search.expansion: 4
axes:
  - zip:
      eval.search.method: [none, none, sgbs, eas-lay, sgbs-eas]
      eval.decode: [greedy, sampling, greedy, greedy, greedy]
      eval.samples: [1, 7, 1, 1, 1]
      eval.search.iterations: [0, 0, 0, 6, 1]
  - zip:
      point.checkpoint: [results/cpu_mtpomo/pre-seed1/model.pt, results/cpu_mtpomo/pre-seed2/model.pt,
                         results/cpu_mtpomo/pre-seed3/model.pt, results/cpu_mtpomo/fge-seed1/model.pt,
                         results/cpu_mtpomo/fge-seed2/model.pt, results/cpu_mtpomo/fge-seed3/model.pt,
                         results/cpu_mtpomo/carm-seed1/model.pt, results/cpu_mtpomo/carm-seed2/model.pt,
                         results/cpu_mtpomo/carm-seed3/model.pt]
      model.strategy: [pre, pre, pre, fge, fge, fge, carm, carm, carm]
      seed: [1, 2, 3, 1, 2, 3, 1, 2, 3]
point_name: "{eval.search.method}-{eval.decode}-{model.strategy}-seed{seed}"
stages:
  train: false
  eval: {suite: mvmoe50, num: 100}
report:
  row: "{eval.search.method}-{eval.decode}-{model.strategy}"
  replicate: seed
  baseline: none-greedy-pre
resources: {cpus_per_task: 1, mem: 4G, time: "02:00:00"}
