# mvmoe_light with PRE: the original decoder query (attention over feasible nodes); the paper's full multi-task settings.
extends: base/mvmoe_protocol.yaml
run:
  name: mvmoe_light_pre
model:
  backbone: mvmoe_light
  strategy: pre
