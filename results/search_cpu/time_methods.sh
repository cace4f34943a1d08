#!/usr/bin/env bash
# The time per instance of each search method of this sweep on one otherwise idle core: the
# points' own s_per_instance were measured two points at a time beside the training campaign, so
# they are upper bounds. Same settings as the sweep file's axes, seed-1 model of each strategy,
# the first NUM instances of each of the 16 MVMoE N = 50 sets, one thread.
#
#   results/search_cpu/time_methods.sh BIN_DIR DATA_ROOT [NUM]     (run from the repository root)
#
# Writes results/search_cpu/timing/idle_core.csv: method, strategy, instances, seconds (the decoding time the
# summary CSV records, summed over the sets), s_per_instance, gap_pct (mean over the sets).
# Stop other work on the machine first: on this 2-vCPU machine the two vCPUs share one core's
# floating-point units, so a busy sibling slows a product-bound decode by up to half.
set -euo pipefail
bin=$(cd "${1:?usage: $0 BIN_DIR DATA_ROOT [NUM]}" && pwd)
data=${2:?usage: $0 BIN_DIR DATA_ROOT [NUM]}
num=${3:-2}
out=results/search_cpu/timing/idle_core.csv
mkdir -p "$(dirname "$out")"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# label and nco-eval options of each method, as configs/sweeps/cpu/search_mtpomo.yaml zips them
methods=(
  "none-greedy|--search none --decode greedy"
  "none-sampling|--search none --decode sampling --samples 7"
  "sgbs|--search sgbs --beam 4 --expansion 4"
  "eas-lay|--search eas-lay --search-iterations 6"
  "sgbs-eas|--search sgbs-eas --search-iterations 1 --beam 4 --expansion 4"
)
echo "method,strategy,instances,seconds,s_per_instance,gap_pct" > "$tmp/timing.csv"
for strategy in pre fge carm; do
  for entry in "${methods[@]}"; do
    label=${entry%%|*}
    # shellcheck disable=SC2086  # the options are words
    "$bin/nco-eval" --config configs/cpu/reproduction_mvmoe.yaml --checkpoint "results/cpu_mtpomo/$strategy-seed1/model.pt" \
      --suite mvmoe50 --num "$num" --threads 1 ${entry#*|} model.backbone=mtpomo "model.strategy=$strategy" eval.seed=2024 \
      "data.root=$data" --out "$tmp/summary.csv" > "$tmp/log.txt" 2>&1 || { cat "$tmp/log.txt" >&2; exit 1; }
    awk -F, -v m="$label" -v s="$strategy" '
      NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
      { n += $col["instances"]; t += $col["time_s"]; g += $col["gap_pct"]; sets++ }
      END { printf "%s,%s,%d,%.3f,%.4f,%.4f\n", m, s, n, t, t / n, g / sets }' "$tmp/summary.csv" | tee -a "$tmp/timing.csv"
  done
done
mv "$tmp/timing.csv" "$out"
echo "wrote $out"
