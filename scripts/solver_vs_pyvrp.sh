#!/usr/bin/env bash
# nco-solve against the published PyVRP (HGS) solutions of the RouteFinder test sets: all 24
# variants at N = 50 and 100, on instances no test uses (the bundled slices are the first 20 of a
# file; this takes the last --num), at each time limit per instance, on the solving thread's CPU
# clock (`nco-solve --clock cpu`), so that a run beside other work gets the search it would get on
# an idle core, only later.
#
#   scripts/solver_vs_pyvrp.sh [--root DATA] [--out DIR] [--num 50] [--times "5 20"] [--sizes "50 100"]
#                              [--jobs 1] [--bin build] [--only "VRPLTW100 VRPTW100"]
#
# --only runs just the named datasets (in the suite's order), so that the cells a question hinges
# on can go first; a later run without it fills in the others.
#
# Writes, per time limit T and dataset D (e.g. VRPTW50):
#   DIR/t<T>/D.csv        nco-solve's per-instance results (index, cost, seconds, iterations, routes,
#                         reference, gap_pct; index is the instance's index in the published file)
#   DIR/t<T>/D.npz        its tours (RL4CO layout), DIR/t<T>/D.npz.meta.json its settings,
#                         DIR/t<T>/D.provenance.txt the build folder's provenance note (its commit)
#   DIR/t<T>/check_D.csv  nco-check of those tours through the env (every one must be feasible)
#   DIR/references/check_D.csv  nco-check of the PyVRP tours of the same instances (which ones the
#                         env accepts)
#   DIR/datasets.txt      the suites' datasets, run or not (what the summary counts against)
# A dataset whose per-instance file is complete is skipped, so the script resumes where it stopped;
# each file is written atomically by the tool that makes it. scripts/solver_summary.py makes the
# table from these files alone.
set -euo pipefail
cd "$(dirname "$0")/.."
root=data out=results/solver_pyvrp num=50 times="5 20" sizes="50 100" jobs=1
bin=build only=""
while [ $# -gt 0 ]; do
  case "$1" in
    --root) root=$2 ;; --out) out=$2 ;; --num) num=$2 ;; --times) times=$2 ;; --sizes) sizes=$2 ;;
    --jobs) jobs=$2 ;; --bin) bin=$2 ;; --only) only=$2 ;;
    -h|--help) sed -n '2,25p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "solver_vs_pyvrp.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift 2
done
complete() { [ -f "$1" ] && [ "$(tail -n +2 "$1" | grep -c .)" -eq "$2" ]; }
mkdir -p "$out/references"
# Every dataset of the suites asked for (with those listed by earlier runs), so that the summary
# counts the ones not run yet, whatever --only chose.
suites=$(for size in $sizes; do "$bin/nco-eval" --list-datasets "routefinder$size" data.root="$root"; done)
listed=$out/datasets.txt
{
  printf '%s\n' "$suites" | cut -f1
  if [ -f "$listed" ]; then cat "$listed"; fi
} | sort -u > "$listed.tmp"
mv "$listed.tmp" "$listed"
for t in $times; do
  mkdir -p "$out/t$t"
  printf '%s\n' "$suites" | while IFS=$'\t' read -r name variant _ _ data reference; do
    if [ -n "$only" ] && ! [[ " $only " == *" $name "* ]]; then continue; fi
    [ -f "$data" ] && [ -f "$reference" ] || { echo "skipped $name: $data or its reference is not in $root"; continue; }
    check_ref="$out/references/check_$name.csv" per_instance="$out/t$t/$name.csv"
    if complete "$check_ref" "$num" && complete "$per_instance" "$num"; then continue; fi
    # The file's instance count, from nco-check's summary line ("checked N: ...") over all of it.
    total=$("$bin/nco-check" --quiet --data "$data" --solutions "$reference" | sed -n 's/^checked \([0-9]*\):.*/\1/p')
    offset=$((total - num))
    complete "$check_ref" "$num" ||
      "$bin/nco-check" --quiet --data "$data" --solutions "$reference" --offset "$offset" --num "$num" --csv "$check_ref" > /dev/null
    if complete "$per_instance" "$num"; then continue; fi
    echo "[$(date -u +%H:%M:%S)] $name: instances $offset-$((total - 1)), $t CPU s each, $jobs job(s)"
    "$bin/nco-solve" --data "$data" --offset "$offset" --num "$num" --time-limit "$t" --clock cpu --jobs "$jobs" \
      --reference "$reference" --out "$out/t$t/$name.npz" --csv "$per_instance.tmp" 2>/dev/null | head -1
    "$bin/nco-check" --quiet --data "$data" --solutions "$out/t$t/$name.npz" --offset "$offset" --num "$num" \
      --solutions-start "$offset" --csv "$out/t$t/check_$name.csv"
    # Which binaries made it: the provenance note of the build folder, where it has one.
    if [ -f "$bin/../provenance.txt" ]; then cp "$bin/../provenance.txt" "$out/t$t/$name.provenance.txt"; fi
    mv "$per_instance.tmp" "$per_instance"   # last: a complete per-instance file means the dataset is done
  done
done
