#!/usr/bin/env bash
# Sets up nco on Debian 12: installs the Debian packages it builds with (only those missing,
# so running it again is cheap), then configures and builds it in build/.
#
#   scripts/setup.sh           the apps
#   scripts/setup.sh --tests   the apps and the test suite (+ python3-numpy for the interop tests,
#                              Slurm's daemons for the job-array test)
#   scripts/setup.sh --plots   also python3-matplotlib, for scripts/plot_gaps.py's charts
set -euo pipefail
cd "$(dirname "$0")/.."

with_tests=OFF
with_plots=OFF
for arg in "$@"; do
  case "$arg" in
    --tests) with_tests=ON ;;
    --plots) with_plots=ON ;;
    *) echo "usage: $0 [--tests] [--plots]" >&2; exit 2 ;;
  esac
done

packages=(
  build-essential cmake ninja-build ccache
  lld                     # LLVM's linker: links a torch executable in under half GNU ld's time
  libtorch-dev            # LibTorch 1.13 (CPU)
  libopenblas0-pthread    # without it Debian's libtorch falls back to the reference BLAS (~30x slower products)
  libgoogle-perftools-dev # tcmalloc: glibc malloc page-faults on every large tensor of the decoding loop
  libsleef-dev            # SLEEF, as ATen uses it: the glimpse's one-pass softmax reproduces torch's bits
  libgloo-dev             # the headers of torch's c10d Gloo backend (distributed training; libgloo0 comes with libtorch)
  libyaml-cpp-dev libspdlog-dev libcli11-dev
  zlib1g-dev              # inflate for .npz files written by np.savez_compressed
)
if [ "$with_tests" = ON ]; then
  packages+=(catch2 nlohmann-json3-dev python3-numpy python3-torch)  # the last two: interop checks
  packages+=(slurmctld slurmd slurm-client)  # nco-sweep's job arrays, tested on a single-node cluster
fi
if [ "$with_plots" = ON ]; then
  packages+=(python3-matplotlib)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "installing: ${missing[*]}"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# ccache cannot cache through a precompiled header without these.
export CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DNCO_BUILD_TESTS="$with_tests" > /dev/null
cmake --build build -j "$(nproc)"
