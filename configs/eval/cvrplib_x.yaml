# Evaluation: CVRPLib set X against the best-known solutions.
#   nco-eval --config configs/eval/cvrplib_x.yaml --checkpoint MODEL --out gaps.csv data.root=DATA
data:
  root: data
eval:
  suite: cvrplib-x
  aug: 8
