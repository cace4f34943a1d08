# Evaluation: ReLD's CVRP200/500 LKH sets.
#   nco-eval --config configs/eval/reld_lkh.yaml --checkpoint MODEL --out gaps.csv data.root=DATA
data:
  root: data
eval:
  suite: reld_lkh
  aug: 8
