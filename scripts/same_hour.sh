#!/bin/bash
# Same-hour rounds against the official code (docs/PERFORMANCE.md, "How to measure"): each round runs
# the official step (scripts/bench_official.py at 1 thread + tcmalloc, its best configuration), then
# nco's "before" binary, then nco's "after" binary on the same workload, so that every ratio compares
# runs minutes apart on the same host. One JSON line per run goes to OUT, tagged with "arm"; the
# 2048^3 mm rate is printed before and after each block (a shared host's state, for the reader).
#
#   scripts/same_hour.sh --official-repo ../official/mvmoe --before OLD/nco-bench --after build/nco-bench \
#                        --data ../shared/data --out docs/perf/DATE_COMMIT_same_hour.jsonl [--rounds 3]
#
# The official checkout is RoyalSkye/Routing-MVMoE; it runs under $PYTHON (python3 by default), which
# needs torch (Debian's python3-torch).
set -euo pipefail

usage() { sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
official=""; before=""; after=""; data=""; out=""; rounds=3
while [ $# -gt 0 ]; do
  case "$1" in
    --official-repo) official=$2; shift 2 ;;
    --before) before=$2; shift 2 ;;
    --after) after=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    -h|--help) usage ;;
    *) echo "same_hour.sh: unknown argument '$1'" >&2; usage ;;
  esac
done
for v in official before after data out; do
  if [ -z "${!v}" ]; then echo "same_hour.sh: --${v/official/official-repo} is required" >&2; exit 2; fi
done
for b in "$before" "$after"; do [ -x "$b" ] || { echo "same_hour.sh: $b is not an executable nco-bench" >&2; exit 2; }; done
[ -d "$official" ] || { echo "same_hour.sh: no official checkout at $official" >&2; exit 2; }
tcmalloc=/usr/lib/x86_64-linux-gnu/libtcmalloc.so.4
[ -f "$tcmalloc" ] || { echo "same_hour.sh: $tcmalloc is missing (Debian: libgoogle-perftools4)" >&2; exit 2; }
python=${PYTHON:-python3}
"$python" -c "import torch" 2>/dev/null ||
  { echo "same_hour.sh: $python cannot import torch: set PYTHON to a python3 that can (Debian: python3-torch)" >&2; exit 2; }
here=$(cd "$(dirname "$0")" && pwd)
tmp="$out.tmp"; : > "$tmp"

official_run() { LD_PRELOAD=$tcmalloc "$python" "$here/bench_official.py" --repo "$official" --threads 1 "$@" 2>&1 | tail -1; }
tag() { python3 -c "import json,sys; d=json.loads(sys.stdin.readline()); d['arm']='$1'; print(json.dumps(d))" >> "$tmp"; tail -1 "$tmp"; }
mm() { "$after" mm 2>&1 | tail -1; }

golden_data="$data/mvmoe/CVRP/cvrp50_uniform.pkl"
eval_args=(eval --backbone mtpomo --from official --checkpoint "$here/../tests/golden/mtpomo/checkpoint_official.pt"
           --data "$golden_data" --instances 40 --best-of 3)

mm
for _ in $(seq "$rounds"); do
  official_run --model mtpomo --n 50 | tag official
  "$before" train --backbone mtpomo --strategy pre --size 50 2>/dev/null | tail -1 | tag before
  "$after" train --backbone mtpomo --strategy pre --size 50 2>/dev/null | tail -1 | tag after
done
mm
for _ in $(seq "$rounds"); do
  official_run --model mvmoe4e --n 50 | tag official
  "$before" train --backbone mvmoe --strategy pre --size 50 --no-flops 2>/dev/null | tail -1 | tag before
  "$after" train --backbone mvmoe --strategy pre --size 50 --no-flops 2>/dev/null | tail -1 | tag after
  official_run --model mtpomo --n 100 --timed 3 | tag official
  "$before" train --backbone mtpomo --strategy pre --size 100 --no-flops 2>/dev/null | tail -1 | tag before
  "$after" train --backbone mtpomo --strategy pre --size 100 --no-flops 2>/dev/null | tail -1 | tag after
done
mm
if [ -f "$golden_data" ]; then
  for _ in $(seq "$rounds"); do
    official_run --mode eval --weights "$here/../tests/golden/mtpomo/weights.pt" --data "$golden_data" --instances 40 --batch 10 |
      tag official-eval
    "$after" "${eval_args[@]}" 2>/dev/null | tail -1 | tag eval-official-bits
    "$after" "${eval_args[@]}" --set eval.fast_attention=true --set eval.factored_decoding=true 2>/dev/null | tail -1 |
      tag eval-fast-path
  done
  mm
else
  echo "same_hour.sh: $golden_data not found: the evaluation rounds are skipped" >&2
fi
mv "$tmp" "$out"
echo "same_hour.sh: $(wc -l < "$out") lines in $out"
