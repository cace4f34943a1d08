# Evaluation: the scalability tables (as large.yaml) with nco's fast attention kernels (AVX-512):
# the same function to float round-off, other bits, so a near-tie may pick another node; at
# N = 1000 an instance x8 decodes in about a third of the official arithmetic's time
# (docs/PERFORMANCE.md, "Fast attention"). Where the CPU lacks AVX-512 the official path runs.
#   nco-eval --config configs/eval/large_fast.yaml --checkpoint MODEL --out gaps.csv data.root=DATA
extends: large.yaml
eval:
  fast_attention: true
