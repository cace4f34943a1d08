# ReLD-STL: the ReLD-MTL architecture trained on one task (spec/reld.md §4: most likely what the paper
# used), with PRE: the original decoder query (attention over feasible nodes). The paper trains it on each of the six training variants:
#   nco-train --config configs/reld_stl_pre.yaml env.variants=[VRPB] run.name=reld_stl_pre_vrpb
extends: base/mvmoe_protocol.yaml
run:
  name: reld_stl_pre_cvrp
env:
  variants: [CVRP]
model:
  backbone: reld
  strategy: pre
