# ReLD-STL: the ReLD-MTL architecture trained on one task (spec/reld.md §4: most likely what the paper
# used), with FGE: attention over every unvisited node (the final probabilities still mask infeasible ones). The paper trains it on each of the six training variants:
#   nco-train --config configs/reld_stl_fge.yaml env.variants=[VRPB] run.name=reld_stl_fge_vrpb
extends: base/mvmoe_protocol.yaml
run:
  name: reld_stl_fge_cvrp
env:
  variants: [CVRP]
model:
  backbone: reld
  strategy: fge
