# Evaluation: the scalability tables (N=200/500/1000, capacity 50); generated sets, 128 instances each.
#   nco-eval --config configs/eval/large.yaml --checkpoint MODEL --out gaps.csv data.root=DATA
data:
  root: data
eval:
  suite: large
  aug: 8
