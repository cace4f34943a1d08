#!/usr/bin/env bash
# HGS's time-warp price aimed at 43 % or 65 % punctual local-search outputs (shares PyVRP has
# aimed its penalties at) instead of 20 % (Vidal's), the load price left at 20 %: instances 920-949 of eight RouteFinder
# time-window test files (the benchmark is 950-999, the repair probe 900-919), 5 CPU s each, one
# instance at a time, seed 1 + index, the three ways at once in the same hour:
#   base: the code of c2bd8ad (both prices towards 20 %);
#   wt43: NCO_HGS_WARP_TARGET=0.43;
#   wt65: NCO_HGS_WARP_TARGET=0.65 (started a few minutes after the other two).
# BIN: a Release build of the project at c2bd8ad with probe_knobs.patch applied (environment
# switches, not in the project).
#   run.sh BIN DATA_ROOT
set -euo pipefail
bin=$1 root=$2 here=$(cd "$(dirname "$0")" && pwd)
sets="vrptw/50 ovrpbtw/50 ovrptw/50 vrpbltw/50 vrptw/100 vrpbltw/100 ovrptw/100 vrpltw/100"
run() {  # config env...
  local config=$1; shift
  for s in $sets; do
    v=${s%/*} n=${s#*/} name=${v}${n}
    [ -f "$here/${name}_$config.csv" ] && continue
    env "$@" "$bin/nco-solve" --data "$root/routefinder/$v/test/$n.npz" --offset 920 --num 30 --method hgs \
      --time-limit 5 --clock cpu --reference "$root/routefinder/$v/test/${n}_sol_pyvrp.npz" \
      --out "$here/${name}_$config.npz" --csv "$here/${name}_$config.csv.tmp" > "$here/${name}_$config.log" 2>&1
    mv "$here/${name}_$config.csv.tmp" "$here/${name}_$config.csv"
  done
}
for s in $sets; do v=${s%/*} n=${s#*/}; [ -f "$here/check_ref_${v}${n}.csv" ] ||
  "$bin/nco-check" --quiet --data "$root/routefinder/$v/test/$n.npz" --solutions "$root/routefinder/$v/test/${n}_sol_pyvrp.npz" \
    --offset 920 --num 30 --csv "$here/check_ref_${v}${n}.csv" > /dev/null; done
run base NCO_PROBE=none &
run wt43 NCO_HGS_WARP_TARGET=0.43 &
run wt65 NCO_HGS_WARP_TARGET=0.65 &
wait
