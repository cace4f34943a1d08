# Single-task POMO with FGE: attention over every unvisited node (the final probabilities still mask infeasible ones).
# One task per run; the paper trains it on each of CVRP, OVRP, VRPB, VRPL, VRPTW, OVRPTW:
#   nco-train --config configs/pomo_fge.yaml env.variants=[VRPTW] run.name=pomo_fge_vrptw
extends: base/mvmoe_protocol.yaml
run:
  name: pomo_fge_cvrp
env:
  variants: [CVRP]
model:
  backbone: pomo
  strategy: fge
