#!/usr/bin/env bash
# One method on RouteFinder's published test sets, instances 900-919 (the benchmark's are
# 950-999), 5 CPU s each, one solving thread, seed 1 + index:
#   run.sh BIN METHOD DATASET...     e.g. run.sh /work/campaign/probe-ecbc2c6/src/build hgs vrpmbtw100
# (NCO_DATA: the published data, default /work/shared/data). Writes <dataset>_<method>.csv (per
# instance), its tours (.npz, RL4CO layout) and .log beside this script, and check_ref_<dataset>.csv (nco-check of PyVRP's tours of
# the same instances); a dataset whose CSV exists is skipped, so an interrupted run resumes (delete
# the .log of an unfinished one first).
set -euo pipefail
bin=$1 method=$2
shift 2
root=${NCO_DATA:-/work/shared/data}
here=$(cd "$(dirname "$0")" && pwd)
for name in "$@"; do
  variant=${name%%[0-9]*} size=${name#"$variant"}
  data=$root/routefinder/$variant/test/$size.npz ref=$root/routefinder/$variant/test/${size}_sol_pyvrp.npz
  [ -f "$here/${name}_$method.csv" ] && continue
  [ -f "$here/check_ref_$name.csv" ] ||
    "$bin/nco-check" --quiet --data "$data" --solutions "$ref" --offset 900 --num 20 --csv "$here/check_ref_$name.csv" > /dev/null
  "$bin/nco-solve" --data "$data" --offset 900 --num 20 --time-limit 5 --clock cpu --jobs 1 --method "$method" \
    --reference "$ref" --out "$here/${name}_$method.npz" --csv "$here/${name}_$method.csv.tmp" > "$here/${name}_$method.log" 2>&1
  mv "$here/${name}_$method.csv.tmp" "$here/${name}_$method.csv"
done
