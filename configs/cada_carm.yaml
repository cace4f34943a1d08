# cada with CARM: FGE plus the constraint-aware modulation of the context, with its residual; the paper's full RouteFinder-protocol settings.
extends: base/routefinder_protocol.yaml
run:
  name: cada_carm
model:
  backbone: cada
  strategy: carm
