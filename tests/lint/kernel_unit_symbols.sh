#!/usr/bin/env bash
# The kernel units compiled for one instruction set (-mavx512f, -mavx2) must define no weak or
# unique symbols: those are the out-of-line copies of inline functions and templates of shared
# headers (std::vector<float>::_M_default_append, std::min<long>, ...). The linker keeps one copy
# of each for the whole program, maybe this unit's, and then code that any CPU runs would carry
# AVX-512 instructions. Defined text (T/t), data and read-only data are the unit's own.
#
#   tests/lint/kernel_unit_symbols.sh OBJECT...     (CMake passes every object of nco_models)
set -euo pipefail
command -v nm > /dev/null || { echo "SKIPPED: nm (binutils) is not installed"; exit 77; }
checked=0 bad=0
for object in "$@"; do
  case $object in
    */kernels/fast_attention.cpp.o|*/kernels/fast_attention_avx2.cpp.o|*/kernels/masked_softmax.cpp.o|*/kernels/sampler_scan_avx512.cpp.o|*/kernels/sampler_scan_avx2.cpp.o) ;;
    *) continue ;;
  esac
  checked=$((checked + 1))
  weak=$(nm -C --defined-only "$object" | awk '$2 ~ /^[WVu]$/' || true)
  if [ -n "$weak" ]; then
    echo "FAIL $(basename "$object"): instantiates code of shared headers:"
    echo "$weak"
    bad=$((bad + 1))
  else
    echo "ok   $(basename "$object"): no weak or unique symbols"
  fi
done
[ "$checked" -gt 0 ] || { echo "FAIL: no kernel object among the arguments"; exit 1; }
[ "$bad" = 0 ]
