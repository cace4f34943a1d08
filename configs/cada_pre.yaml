# cada with PRE: the original decoder query (attention over feasible nodes); the paper's full RouteFinder-protocol settings.
extends: base/routefinder_protocol.yaml
run:
  name: cada_pre
model:
  backbone: cada
  strategy: pre
