# reld with PRE: the original decoder query (attention over feasible nodes); the paper's full multi-task settings.
extends: base/mvmoe_protocol.yaml
run:
  name: reld_pre
model:
  backbone: reld
  strategy: pre
