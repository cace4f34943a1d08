#!/usr/bin/env bash
# scripts/solver_vs_pyvrp.sh end to end on the bundled RouteFinder slices: two instances of two
# datasets (named by --only) at 1 CPU second each. Checks that
#   * only the named datasets run, each with its per-instance file, its tours' nco-check (every
#     tour feasible) and the nco-check of the PyVRP references of the same instances;
#   * a second run finds them complete and solves nothing again (the benchmark resumes);
#   * the suite's datasets are listed (datasets.txt), and scripts/solver_summary.py makes a table
#     row of each from those files alone, the ones not run with dashes, counted in its totals
#     (where python3 is installed; the script needs nothing beyond it).
#
#   tests/solver/solver_vs_pyvrp.sh BIN_DIR SOURCE_DIR DATA_DIR
set -euo pipefail
bin=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
data=$(cd "$3" && pwd)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
fail() { echo "FAILED: $*"; exit 1; }
rows() { tail -n +2 "$1" | grep -c .; }

run() {
  "$src/scripts/solver_vs_pyvrp.sh" --root "$data" --out "$out" --num 2 --times 1 --sizes 50 --jobs 1 --bin "$bin" \
    --only "VRPTW50 CVRP50"
}
first=$(run)
echo "$first"
for name in VRPTW50 CVRP50; do
  [ -f "$out/t1/$name.csv" ] || fail "no per-instance file for $name"
  [ "$(rows "$out/t1/$name.csv")" -eq 2 ] || fail "$name.csv does not hold 2 instances"
  [ "$(rows "$out/references/check_$name.csv")" -eq 2 ] || fail "no reference check of 2 instances for $name"
  # nco-check's second column is 1 for a tour the env accepts.
  [ "$(tail -n +2 "$out/t1/check_$name.csv" | cut -d, -f2 | grep -c '^1$')" -eq 2 ] || fail "an nco tour of $name is refused"
  # The slices hold 20 instances; the benchmark takes the last --num of a file.
  [ "$(tail -n +2 "$out/t1/$name.csv" | cut -d, -f1 | tr '\n' ' ')" = "18 19 " ] || fail "$name did not solve instances 18-19"
done
# The whole suite is listed for the summary's totals, run or not.
[ "$(grep -c . "$out/datasets.txt")" -eq "$("$bin/nco-eval" --list-datasets routefinder50 data.root="$data" | grep -c .)" ] ||
  fail "datasets.txt does not list the routefinder50 suite"
others=$(find "$out/t1" -name '*.csv' ! -name 'VRPTW50.csv' ! -name 'CVRP50.csv' ! -name 'check_VRPTW50.csv' ! -name 'check_CVRP50.csv')
[ -z "$others" ] || fail "--only ran other datasets: $others"

second=$(run)
if echo "$second" | grep -q "CPU s each"; then fail "the second run solved again: $second"; fi

if command -v python3 > /dev/null; then
  table=$(python3 "$src/scripts/solver_summary.py" "$out")
  echo "$table"
  for name in VRPTW50 CVRP50; do
    echo "$table" | grep -q "^| $name |" || fail "the summary has no row for $name"
  done
  echo "$table" | grep -q "^| VRPL50 | - | - |" || fail "the summary does not list VRPL50, not run, with dashes"
  echo "$table" | grep -q ": 2 of 24 datasets run" || fail "the summary does not count the 22 datasets not run"
else
  echo "python3 not installed: the summary table was not checked"
fi
echo "solver_vs_pyvrp.sh: passed"
