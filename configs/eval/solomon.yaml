# Evaluation: Solomon VRPTW instances (costs only: no BKS shipped).
#   nco-eval --config configs/eval/solomon.yaml --checkpoint MODEL --out gaps.csv data.root=DATA
data:
  root: data
eval:
  suite: solomon
  aug: 8
