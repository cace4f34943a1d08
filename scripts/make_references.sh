#!/usr/bin/env bash
# References for the generated evaluation suites, made with nco's own classical solver (nco-solve),
# so that those suites report gaps instead of bare costs:
#
#   DATA_ROOT/generated/large/<variant><N>.pkl and nco_sisr_<variant><N>.pkl
#       suite `large`: CVRP, VRPL, VRPTW, OVRP, OVRPTW, VRPB at N = 200, 500, 1000, capacity 50
#   DATA_ROOT/generated/routefinder50-generated/<variant>50.npz and nco_sisr_<variant>50.npz
#       suite `routefinder50-generated`: the 24 RouteFinder-protocol variants at N = 50
#
# The instance files hold exactly the instances the suites would generate themselves (the same
# generator and seed, eval.seed = 2024, eval.generated_num = 128 instances); once a pair exists
# the suite evaluates the file against its references (row `ref` = nco_sisr).
#
#   scripts/make_references.sh [--root DIR] [--suite large|routefinder50-generated|all]
#                              [--num 128] [--seed 2024] [--jobs J] [--sizes "200 500 1000"]
#                              [--variants "CVRP VRPTW"] [--time-limit S | --iterations I]
#
# Time limits default to 10 s per instance at N = 50, 30 s at 200, 60 s at 500 and 120 s at 1000
# (the large suite then takes about 2.5 core-hours per variant at N = 1000; --jobs spreads it).
set -euo pipefail
cd "$(dirname "$0")/.."

root=data suite=all num=128 seed=2024 jobs=1 sizes="200 500 1000" variants="" time_limit="" iterations=""
bin=${NCO_BIN:-build}
while [ $# -gt 0 ]; do
  case "$1" in
    --root) root=$2; shift 2 ;;
    --suite) suite=$2; shift 2 ;;
    --num) num=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --sizes) sizes=$2; shift 2 ;;
    --variants) variants=$2; shift 2 ;;
    --time-limit) time_limit=$2; shift 2 ;;
    --iterations) iterations=$2; shift 2 ;;
    -h|--help) sed -n '2,22p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "make_references.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
case "$suite" in large|routefinder50-generated|all) ;; *) echo "make_references.sh: --suite must be large, routefinder50-generated or all" >&2; exit 2 ;; esac
for tool in nco-gen nco-solve; do
  [ -x "$bin/$tool" ] || { echo "make_references.sh: $bin/$tool not built (run scripts/setup.sh)" >&2; exit 2; }
done

budget() {  # the solver's budget for N customers
  if [ -n "$iterations" ]; then echo "--iterations $iterations"; return; fi
  if [ -n "$time_limit" ]; then echo "--time-limit $time_limit"; return; fi
  case "$1" in 50) echo "--time-limit 10" ;; 200) echo "--time-limit 30" ;; 500) echo "--time-limit 60" ;; *) echo "--time-limit 120" ;; esac
}

make_set() {  # protocol variant size capacity-args folder extension
  local protocol=$1 variant=$2 size=$3 capacity=$4 dir=$5 ext=$6
  local name
  name=$(echo "$variant" | tr 'A-Z' 'a-z')$size$ext
  mkdir -p "$dir"
  if [ -f "$dir/nco_sisr_$name" ]; then echo "exists: $dir/nco_sisr_$name"; return; fi
  "$bin/nco-gen" --protocol "$protocol" --variant "$variant" --size "$size" $capacity --num "$num" --seed "$seed" --out "$dir/$name"
  # shellcheck disable=SC2046
  "$bin/nco-solve" --data "$dir/$name" --protocol "$protocol" --variant "$variant" $(budget "$size") --jobs "$jobs" \
    --out "$dir/nco_sisr_$name"
}

if [ "$suite" = large ] || [ "$suite" = all ]; then
  for v in ${variants:-CVRP VRPL VRPTW OVRP OVRPTW VRPB}; do
    for n in $sizes; do make_set mvmoe "$v" "$n" "--capacity 50" "$root/generated/large" .pkl; done
  done
fi
if [ "$suite" = routefinder50-generated ] || [ "$suite" = all ]; then
  all_rf="CVRP OVRP VRPB VRPL VRPTW OVRPTW OVRPB OVRPL VRPBL VRPBTW VRPLTW OVRPBL OVRPBTW OVRPLTW VRPBLTW OVRPBLTW
          VRPMB OVRPMB VRPMBL VRPMBTW OVRPMBL OVRPMBTW VRPMBLTW OVRPMBLTW"
  for v in ${variants:-$all_rf}; do make_set routefinder "$v" 50 "" "$root/generated/routefinder50-generated" .npz; done
fi
