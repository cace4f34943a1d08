# routefinder with PRE: the original decoder query (attention over feasible nodes); the paper's full RouteFinder-protocol settings.
extends: base/routefinder_protocol.yaml
run:
  name: routefinder_pre
model:
  backbone: routefinder
  strategy: pre
train:
  reward_normalization: exponential  # RouteFinder divides rewards by per-variant running means
