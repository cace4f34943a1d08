# reld with FGE: attention over every unvisited node (the final probabilities still mask infeasible ones); the paper's full multi-task settings.
extends: base/mvmoe_protocol.yaml
run:
  name: reld_fge
model:
  backbone: reld
  strategy: fge
