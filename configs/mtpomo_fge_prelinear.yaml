# Ablation: FGE with two d x d linear layers enhancing h_C in place of CARM (+33.02K parameters).
extends: base/mvmoe_protocol.yaml
run:
  name: mtpomo_fge_prelinear
model:
  backbone: mtpomo
  strategy: fge_prelinear
