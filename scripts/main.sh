#!/usr/bin/env bash
# The main job on the bundled data (README): sets nco up, replays the published reference
# solutions bundled in tests/data through the environment's rules for all 16 MVMoE variants,
# then trains MTPOMO-CARM on the six MVMoE training variants at CPU size (about 5 minutes),
# validating after every epoch. Results go to runs/demo/.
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

echo "== training MTPOMO-CARM (configs/cpu/mtpomo_carm.yaml)"
rm -rf "$out/train"
build/nco-train --config configs/cpu/mtpomo_carm.yaml run.dir="$out/train"
echo "per-instance verdicts: $out/check_*.csv; training run: $out/train (metrics.csv, validation.csv, model.pt)"
