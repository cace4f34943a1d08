# ReLD-STL: the ReLD-MTL architecture trained on one task (spec/reld.md §4: most likely what the paper
# used), with CARM: FGE plus the constraint-aware modulation of the context, with its residual. The paper trains it on each of the six training variants:
#   nco-train --config configs/reld_stl_carm.yaml env.variants=[VRPB] run.name=reld_stl_carm_vrpb
extends: base/mvmoe_protocol.yaml
run:
  name: reld_stl_carm_cvrp
env:
  variants: [CVRP]
model:
  backbone: reld
  strategy: carm
