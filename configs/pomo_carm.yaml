# Single-task POMO with CARM: FGE plus the constraint-aware modulation of the context, with its residual.
# One task per run; the paper trains it on each of CVRP, OVRP, VRPB, VRPL, VRPTW, OVRPTW:
#   nco-train --config configs/pomo_carm.yaml env.variants=[VRPTW] run.name=pomo_carm_vrptw
extends: base/mvmoe_protocol.yaml
run:
  name: pomo_carm_cvrp
env:
  variants: [CVRP]
model:
  backbone: pomo
  strategy: carm
