# routefinder with CARM: FGE plus the constraint-aware modulation of the context, with its residual; the paper's full RouteFinder-protocol settings.
extends: base/routefinder_protocol.yaml
run:
  name: routefinder_carm
model:
  backbone: routefinder
  strategy: carm
train:
  reward_normalization: exponential  # RouteFinder divides rewards by per-variant running means
