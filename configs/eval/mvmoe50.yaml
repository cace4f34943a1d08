# Evaluation: Table 3-style multi-task gaps at N=50 (MTPOMO, MVMoE, ReLD), x8, all 1000 instances.
#   nco-eval --config configs/eval/mvmoe50.yaml --checkpoint MODEL --out gaps.csv data.root=DATA
data:
  root: data
eval:
  suite: mvmoe50
  aug: 8
