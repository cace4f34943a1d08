# mvmoe_light with CARM: FGE plus the constraint-aware modulation of the context, with its residual; the paper's full multi-task settings.
extends: base/mvmoe_protocol.yaml
run:
  name: mvmoe_light_carm
model:
  backbone: mvmoe_light
  strategy: carm
