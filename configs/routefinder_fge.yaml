# routefinder with FGE: attention over every unvisited node (the final probabilities still mask infeasible ones); the paper's full RouteFinder-protocol settings.
extends: base/routefinder_protocol.yaml
run:
  name: routefinder_fge
model:
  backbone: routefinder
  strategy: fge
train:
  reward_normalization: exponential  # RouteFinder divides rewards by per-variant running means
