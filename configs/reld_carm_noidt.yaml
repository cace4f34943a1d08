# Ablation (the paper's ReLD table): ReLD-CARM without the identity mapping h_last + W_idt C_t.
extends: base/mvmoe_protocol.yaml
run:
  name: reld_carm_noidt
model:
  backbone: reld
  strategy: carm
  idt: false
