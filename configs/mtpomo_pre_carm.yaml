# Ablation (the paper's table "FGE and CARM"): CARM under the PRE attention mask.
extends: base/mvmoe_protocol.yaml
run:
  name: mtpomo_pre_carm
model:
  backbone: mtpomo
  strategy: pre_carm
