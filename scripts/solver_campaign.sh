#!/usr/bin/env bash
# The measurements of docs/SOLVER.md: nco-solve on the published MVMoE test sets against the
# references the official Tester uses (the mvmoe50 / mvmoe100 suites), and on CVRPLib X.
#
#   scripts/solver_campaign.sh [--root DATA] [--out DIR] [--num50 30] [--num100 20] [--t50 5] [--t100 10]
#                              [--x 10] [--tx 30] [--jobs 2]
#
# Writes DIR/<dataset>.csv (per instance), DIR/check_<dataset>.csv (nco-check of the reference: which
# references replay feasible through the env) and DIR/summary.csv: dataset, reference, instances,
# mean gap, env-feasible references, mean gap over those, seconds per instance. CVRPLib: DIR/x.csv.
set -euo pipefail
cd "$(dirname "$0")/.."
root=data out=runs/solver_campaign num50=30 num100=20 t50=5 t100=10 x=10 tx=30 jobs=2
bin=${NCO_BIN:-build}
while [ $# -gt 0 ]; do
  case "$1" in
    --root) root=$2 ;; --out) out=$2 ;; --num50) num50=$2 ;; --num100) num100=$2 ;; --t50) t50=$2 ;;
    --t100) t100=$2 ;; --x) x=$2 ;; --tx) tx=$2 ;; --jobs) jobs=$2 ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "solver_campaign.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift 2
done
mkdir -p "$out"
echo "dataset,reference,instances,gap_pct,feasible_references,gap_feasible_pct,seconds" > "$out/summary.csv"
for suite in mvmoe50 mvmoe100; do
  if [ $suite = mvmoe50 ]; then num=$num50 t=$t50; else num=$num100 t=$t100; fi
  "$bin/nco-eval" --list-datasets $suite data.root="$root" | while IFS=$'\t' read -r name variant _ _ data reference; do
    [ -f "$data" ] && [ -f "$reference" ] || { echo "skipped $name (not in $root)"; continue; }
    echo "$name: $num instances, $t s each"
    "$bin/nco-solve" --data "$data" --variant "$variant" --num "$num" --time-limit "$t" --jobs "$jobs" \
      --reference "$reference" --out "$out/$name.pkl" --csv "$out/$name.csv" 2>/dev/null | head -1
    "$bin/nco-check" --quiet --data "$data" --variant "$variant" --solutions "$reference" --num "$num" \
      --csv "$out/check_$name.csv" > /dev/null
    ref_name=$(basename "$reference" | sed "s/_$(basename "$data")//")
    paste -d, <(tail -n +2 "$out/$name.csv") <(tail -n +2 "$out/check_$name.csv" | cut -d, -f2) |
      awk -F, -v n="$name" -v r="$ref_name" '{g+=$7; s+=$3; c++; if ($8==1) {fg+=$7; fc++}}
        END {printf "%s,%s,%d,%.4f,%d,%s,%.2f\n", n, r, c, g/c, fc, fc ? sprintf("%.4f", fg/fc) : "", s/c}' >> "$out/summary.csv"
  done
done
echo "instance,bks,cost,gap_pct" > "$out/x.csv"
ls "$root"/cvrplib-x/*.vrp 2>/dev/null | awk -F'-n' '{split($2, a, "-"); print a[1], $0}' | sort -n | head -"$x" |
  while read -r _ vrp; do
    stem=${vrp%.vrp}
    "$bin/nco-solve" --data "$vrp" --reference "$stem.sol" --time-limit "$tx" --out "$out/$(basename "$stem").sol" \
      --csv "$out/x_$(basename "$stem").csv" 2>/dev/null | head -1
    tail -1 "$out/x_$(basename "$stem").csv" | awk -F, -v n="$(basename "$stem")" '{printf "%s,%s,%s,%s\n", n, $6, $2, $7}' >> "$out/x.csv"
  done
cat "$out/summary.csv" "$out/x.csv"
