# Ablation: FGE with two d x d linear layers enhancing the attention output (+33.02K parameters).
extends: base/mvmoe_protocol.yaml
run:
  name: mtpomo_fge_postlinear
model:
  backbone: mtpomo
  strategy: fge_postlinear
