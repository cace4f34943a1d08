// sampler_scan.h's scan compiled for AVX2 + FMA; no torch header, no code of shared headers
// (tests/lint/kernel_unit_symbols.sh).
#include "models/kernels/sampler_scan.h"

#if defined(__AVX2__) && defined(__FMA__)
#include "models/kernels/sampler_scan_impl.h"
#endif

namespace nco::model::kernels {

#if defined(__AVX2__) && defined(__FMA__)
namespace {
RowScan scan_row(const float* p, const uint32_t* words, uint64_t* bits, double* approx, int64_t m) {
  return scan_row_impl(p, words, bits, approx, m);
}
}  // namespace

ScanRow avx2_sampler_scan() { return &scan_row; }
#else
ScanRow avx2_sampler_scan() { return nullptr; }
#endif

}  // namespace nco::model::kernels
