# Single-task POMO with PRE: the original decoder query (attention over feasible nodes).
# One task per run; the paper trains it on each of CVRP, OVRP, VRPB, VRPL, VRPTW, OVRPTW:
#   nco-train --config configs/pomo_pre.yaml env.variants=[VRPTW] run.name=pomo_pre_vrptw
extends: base/mvmoe_protocol.yaml
run:
  name: pomo_pre_cvrp
env:
  variants: [CVRP]
model:
  backbone: pomo
  strategy: pre
