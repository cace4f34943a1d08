# Evaluation: the paper's RouteFinder/CaDA tables (16 seen + 8 MB unseen variants, N=100), x8.
#   nco-eval --config configs/eval/routefinder100.yaml --checkpoint MODEL --out gaps.csv data.root=DATA
data:
  root: data
eval:
  suite: routefinder100
  aug: 8
