// sampler_scan.h's scan compiled for AVX-512 F + DQ (64-bit integer conversions in hardware); no
// torch header, no code of shared headers (tests/lint/kernel_unit_symbols.sh).
#include "models/kernels/sampler_scan.h"

#if defined(__AVX512F__) && defined(__AVX512DQ__)
#include "models/kernels/sampler_scan_impl.h"
#endif

namespace nco::model::kernels {

#if defined(__AVX512F__) && defined(__AVX512DQ__)
namespace {
RowScan scan_row(const float* p, const uint32_t* words, uint64_t* bits, double* approx, int64_t m) {
  return scan_row_impl(p, words, bits, approx, m);
}
}  // namespace

ScanRow avx512_sampler_scan() { return &scan_row; }
#else
ScanRow avx512_sampler_scan() { return nullptr; }
#endif

}  // namespace nco::model::kernels
