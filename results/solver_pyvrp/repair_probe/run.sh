#!/usr/bin/env bash
# HGS's repair of infeasible offspring, three ways, on instances 900-919 (the benchmark is 950-999),
# 5 CPU s each, one instance at a time: the code as it is (base: one repair at 10x the penalty),
# Vidal 2012's escalation (escalate: a second repair at 100x where the first leaves it infeasible)
# and a higher feasible share for the penalty's adaptation (target43: 0.43 instead of 0.2);
# escalate_t43, run afterwards in another hour: the two together.
# BIN: a Release build of the project with probe_knobs.patch applied (environment switches).
#   run.sh BIN DATA_ROOT
set -euo pipefail
bin=$1 root=$2 here=$(cd "$(dirname "$0")" && pwd)
sets="ovrptw/50 ovrpbtw/50 ovrpbltw/50 vrptw/50 vrpbltw/50 vrpmbltw/50 vrptw/100 vrpbltw/100 ovrptw/100 cvrp/100 vrpbl/100
      ovrpltw/50 ovrpmbtw/50 ovrpmbltw/50"
run() {  # config env...
  local config=$1; shift
  for s in $sets; do
    v=${s%/*} n=${s#*/} name=${v}${n}
    [ -f "$here/${name}_$config.csv" ] && continue
    env "$@" "$bin/nco-solve" --data "$root/routefinder/$v/test/$n.npz" --offset 900 --num 20 --method hgs \
      --time-limit 5 --clock cpu --reference "$root/routefinder/$v/test/${n}_sol_pyvrp.npz" \
      --out "$here/${name}_$config.npz" --csv "$here/${name}_$config.csv.tmp" > "$here/${name}_$config.log" 2>&1
    mv "$here/${name}_$config.csv.tmp" "$here/${name}_$config.csv"
  done
}
run base NCO_PROBE=none &
run escalate NCO_HGS_ESCALATE=1 &
run target43 NCO_HGS_TARGET=0.43 &
run escalate_t43 NCO_HGS_ESCALATE=1 NCO_HGS_TARGET=0.43 &  # added afterwards (2026-12-24 18:30 UTC), another hour
wait
for s in $sets; do v=${s%/*} n=${s#*/}; [ -f "$here/check_ref_${v}${n}.csv" ] ||
  "$bin/nco-check" --quiet --data "$root/routefinder/$v/test/$n.npz" --solutions "$root/routefinder/$v/test/${n}_sol_pyvrp.npz" \
    --offset 900 --num 20 --csv "$here/check_ref_${v}${n}.csv" > /dev/null; done
