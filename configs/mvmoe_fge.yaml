# mvmoe with FGE: attention over every unvisited node (the final probabilities still mask infeasible ones); the paper's full multi-task settings.
extends: base/mvmoe_protocol.yaml
run:
  name: mvmoe_fge
model:
  backbone: mvmoe
  strategy: fge
