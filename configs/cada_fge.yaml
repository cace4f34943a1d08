# cada with FGE: attention over every unvisited node (the final probabilities still mask infeasible ones); the paper's full RouteFinder-protocol settings.
extends: base/routefinder_protocol.yaml
run:
  name: cada_fge
model:
  backbone: cada
  strategy: fge
