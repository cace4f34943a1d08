#!/usr/bin/env bash
# The main job on the bundled data (README): sets nco up, replays the published reference
# solutions bundled in tests/data through the environment's rules for all 16 MVMoE variants,
# and generates validation sets for both protocols. Results go to runs/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh

out=runs/demo
mkdir -p "$out"
data=tests/data/mvmoe
echo "== reference solutions (first 20 instances of each N=50 test set) through the env's rules"
for dir in "$data"/*/; do
  variant=$(basename "$dir")
  low=$(echo "$variant" | tr '[:upper:]' '[:lower:]')
  for solver in hgs or_tools_200s; do
    sol="$dir/${solver}_${low}50_uniform.pkl"
    [ -f "$sol" ] || continue
    printf '%-9s %-14s ' "$variant" "$solver"
    build/nco-check --quiet --data "$dir/${low}50_uniform.pkl" --solutions "$sol" --csv "$out/check_${low}_${solver}.csv"
  done
done

echo "== validation sets from the protocols' generators"
build/nco-gen --config configs/data/mvmoe_val.yaml --variant VRPTW --num 1000 --out "$out/vrptw50_val.pkl"
build/nco-gen --config configs/data/routefinder_val.yaml --num 128 --out "$out/rf_mixed100_val.npz"
echo "per-instance verdicts: $out/check_*.csv"
