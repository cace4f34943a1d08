#!/usr/bin/env bash
# The main job on the bundled data (README): sets nco up, replays the published reference
# solutions bundled in tests/data through the environment's rules for all 16 MVMoE variants,
# then trains MTPOMO-CARM on the six MVMoE training variants at CPU size (about 5 minutes),
# validating after every epoch, and evaluates the trained model on the bundled slices of all 16
# N=50 test sets (x8 augmentation, gaps against the official references); last, nco-solve on the
# bundled VRPTW slice against its HGS references. Results go to runs/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --plots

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

echo "== evaluating it on the 16 bundled N=50 slices (suite mvmoe50 over tests/data)"
build/nco-eval --checkpoint "$out/train/model.pt" --suite mvmoe50 data.root=tests/data \
  --out "$out/gaps.csv" --per-instance "$out/gaps_per_instance.csv"
/usr/bin/python3 scripts/plot_gaps.py "$out/gaps.csv" --png "$out/gaps.png" --md "$out/gaps.md"

echo "== nco's classical solver (--method auto: HGS here) on the bundled VRPTW slice (20 instances, 1 s each), against the published HGS references"
build/nco-solve --data "$data/VRPTW/vrptw50_uniform.pkl" --time-limit 1 --jobs "$(nproc)" \
  --reference "$data/VRPTW/hgs_vrptw50_uniform.pkl" --out "$out/solver_vrptw50.pkl" --csv "$out/solver_vrptw50.csv"
echo "per-instance verdicts: $out/check_*.csv; training run: $out/train (metrics.csv, validation.csv, model.pt);"
echo "gaps: $out/gaps.csv, $out/gaps.md, $out/gaps.png; solver: $out/solver_vrptw50.pkl, $out/solver_vrptw50.csv"
