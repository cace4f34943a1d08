#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for SECONDS (default 120),
# starting from its kept corpus (tests/fuzz/corpus/<target>). Findings (crash-*, leak-*,
# timeout-*) land in fuzz-corpus/findings/, the grown corpora in fuzz-corpus/<target>/.
#   scripts/fuzz.sh [SECONDS] [--torch]
# --torch also builds the torch libraries with clang (minutes) for the checkpoint target.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-120}
torch=OFF
[ "${2:-}" = "--torch" ] && torch=ON
command -v clang++-14 > /dev/null || { echo "needs clang-14 and libclang-rt-14-dev (apt-get install clang-14 libclang-rt-14-dev)" >&2; exit 2; }
targets="pickle npz text_formats torch_archive"
build=build-fuzz
if [ "$torch" = ON ]; then targets=checkpoint; build=build-fuzz-torch; fi
cmake -S . -B "$build" -G Ninja -DNCO_FUZZ=ON -DNCO_FUZZ_TORCH="$torch" -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo > /dev/null
cmake --build "$build" -j "$(nproc)"

mkdir -p fuzz-corpus/findings
for name in $targets; do
  corpus=fuzz-corpus/$name
  mkdir -p "$corpus"
  cp -n tests/fuzz/corpus/"$name"/* "$corpus"/ 2>/dev/null || true
  case $name in  # the bundled test files seed the readers of their formats
    pickle) cp -n tests/data/mvmoe/CVRP/*.pkl tests/data/mvmoe/VRPBLTW/*.pkl tests/data/mvmoe/VRPTW/*.pkl "$corpus"/ ;;
    text_formats) cp -n tests/data/cvrplib/* tests/data/solomon/* tests/data/reld/* "$corpus"/ ;;
  esac
  echo "== fuzz_$name for ${seconds}s"
  "$build"/tests/fuzz/fuzz_$name "$corpus" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=4096 \
    -artifact_prefix=fuzz-corpus/findings/ -print_final_stats=1 2>&1 | grep -E '^(stat::number_of_executed_units|stat::peak_rss|#[0-9]+ *DONE)|ERROR|SUMMARY' || true
done
echo "findings: $(ls fuzz-corpus/findings | wc -l) files in fuzz-corpus/findings/"
