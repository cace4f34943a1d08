# Evaluation: the paper's multi-task tables on the MVMoE protocol (N=100), x8, all 1000 instances.
#   nco-eval --config configs/eval/mvmoe100.yaml --checkpoint MODEL --out gaps.csv data.root=DATA
data:
  root: data
eval:
  suite: mvmoe100
  aug: 8
