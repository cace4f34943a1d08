#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for SECONDS (default 120),
# seeded with the bundled test files. Findings (crash-*, leak-*, timeout-*) land in fuzz-corpus/.
#   scripts/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-120}
command -v clang++-14 > /dev/null || { echo "needs clang-14 and libclang-rt-14-dev (apt-get install clang-14 libclang-rt-14-dev)" >&2; exit 2; }
cmake -S . -B build-fuzz -G Ninja -DNCO_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo > /dev/null
cmake --build build-fuzz -j "$(nproc)"

seed() {  # seed corpus dir for a target
  local dir=fuzz-corpus/$1
  mkdir -p "$dir"
  shift
  for f in "$@"; do cp -n "$f" "$dir/" 2>/dev/null || true; done
  echo "$dir"
}
mkdir -p fuzz-corpus/findings
pkl=$(seed pickle tests/data/mvmoe/CVRP/*.pkl tests/data/mvmoe/VRPBLTW/*.pkl tests/data/mvmoe/VRPTW/hgs_*.pkl)
npz=$(seed npz)
if [ -z "$(ls -A "$npz")" ]; then  # seed with files our own writer produces
  build/nco-gen --protocol routefinder --variant OVRPMBLTW --size 5 --num 2 --out "$npz/seed.npz" > /dev/null 2>&1 || true
fi
txt=$(seed text tests/data/cvrplib/* tests/data/solomon/*)
pt=$(seed torch_archive tests/fuzz/seed_small.pt)

for target in pickle:$pkl npz:$npz text_formats:$txt torch_archive:$pt; do
  name=${target%%:*}
  corpus=${target#*:}
  echo "== fuzz_$name for ${seconds}s"
  build-fuzz/tests/fuzz/fuzz_$name "$corpus" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 \
    -artifact_prefix=fuzz-corpus/findings/ -print_final_stats=1 2>&1 | grep -E '^(stat::number_of_executed_units|stat::peak_rss|#[0-9]+ *DONE)|ERROR|SUMMARY' || true
done
echo "findings: $(ls fuzz-corpus/findings | wc -l) files in fuzz-corpus/findings/"
