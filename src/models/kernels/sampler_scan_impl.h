// The body of the sampler's scan (sampler_scan.h), included by one unit per instruction set.
// Everything here has internal linkage, so no unit's instructions reach code another CPU runs
// (tests/lint/kernel_unit_symbols.sh). Branch-free, so that the compiler vectorises the loop.
#pragma once

#include <cstdint>
#include <cstring>

#include "models/kernels/sampler_scan.h"

namespace nco::model::kernels {
namespace {

constexpr double kUnitScale = 1.0 / 9007199254740992.0;  // 2^-53: torch's double in [0, 1)
constexpr double kLn2 = 0.69314718055994530942;

// -log(1 - u), u = bits * 2^-53 > 0. With s = u / (2 - u) (u < 1/2, s < 1/3) it is 2 atanh(s);
// otherwise, with 1 - u = 2^e m (exact in double; m in [1, 2)) and s = (m - 1) / (m + 1) < 1/3,
// it is -e ln 2 - 2 atanh(s), where 2 atanh(s) = log m <= ln 2 and -e ln 2 >= 2 ln 2 (e <= -2,
// or e = -1 with m = 1), so the result is at least as large as the atanh term.
// atanh(s) / s = 1 + s^2/3 + s^4/5 + ..., cut after s^8/9: the rest is below
// s^10 / 11 / (1 - s^2) = 1.7e-6 at s = 1/3, the relative error bound of both branches (double
// round-off, ~1e-15, aside; a fused multiply-add only lowers that).
// v < 2^52 as a double, exactly, with integer and double operations that every vector unit has
// (AVX2 converts no 64-bit integers): v in the mantissa of 2^52, minus 2^52.
inline double small_integer_as_double(uint64_t v) {
  constexpr uint64_t kTwo52Bits = uint64_t{0x433} << 52;
  const uint64_t with_exponent = v | kTwo52Bits;
  double d;
  std::memcpy(&d, &with_exponent, sizeof d);
  return d - 4503599627370496.0;
}

inline double approx_exponential(uint64_t bits) {
  // u = bits * 2^-53 exactly: bits < 2^53 is its high 21 and low 32 bits, each exact, summed
  // exactly (the sum is bits itself).
  const double u = (small_integer_as_double(bits >> 32) * 4294967296.0 + small_integer_as_double(bits & 0xffffffffu)) *
                   kUnitScale;
  const double x = 1.0 - u;
  uint64_t xbits;
  std::memcpy(&xbits, &x, sizeof xbits);
  const double exponent = small_integer_as_double((xbits >> 52) & 0x7ff) - 1023.0;
  const uint64_t mbits = (xbits & ((uint64_t{1} << 52) - 1)) | (uint64_t{1023} << 52);
  double m;
  std::memcpy(&m, &mbits, sizeof m);
  const bool small = u < 0.5;
  const double s = (small ? u : m - 1.0) / (small ? 2.0 - u : m + 1.0);
  const double s2 = s * s;
  const double atanh2 = 2.0 * s * (1.0 + s2 * (1.0 / 3 + s2 * (1.0 / 5 + s2 * (1.0 / 7 + s2 * (1.0 / 9)))));
  return small ? atanh2 : -(exponent * kLn2) - atanh2;
}

// The Mersenne twister's output function (MT19937's tempering of a state word).
inline uint32_t temper(uint32_t y) {
  y ^= y >> 11;
  y ^= (y << 7) & 0x9d2c5680u;
  y ^= (y << 15) & 0xefc60000u;
  y ^= y >> 18;
  return y;
}

inline RowScan scan_row_impl(const float* p, const uint32_t* words, uint64_t* bits, double* approx, int64_t m) {
  int invalid = 0, positive = 0, zero_draw = 0;
  for (int64_t j = 0; j < m; ++j) {
    const float v = p[j];
    // torch's 64-bit draw: the first output the high half; the low 53 bits make the double.
    const uint64_t b = ((static_cast<uint64_t>(temper(words[2 * j])) << 32) | temper(words[2 * j + 1])) &
                       ((uint64_t{1} << 53) - 1);
    bits[j] = b;
    invalid |= !(v >= 0.0f && v <= 3.4028234663852886e38f);  // NaN fails both
    positive |= v > 0.0f;
    zero_draw |= b == 0;
    const double a = static_cast<double>(v) / approx_exponential(b);
    approx[j] = (v > 0.0f && b != 0) ? a : 0.0;
  }
  // The largest in eight running lanes (a reduction without an order to keep: max is exact).
  double lanes[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int64_t j = 0;
  for (; j + 8 <= m; j += 8) {
    for (int k = 0; k < 8; ++k) lanes[k] = approx[j + k] > lanes[k] ? approx[j + k] : lanes[k];
  }
  double largest = 0.0;
  for (; j < m; ++j) largest = approx[j] > largest ? approx[j] : largest;
  for (const double l : lanes) largest = l > largest ? l : largest;
  RowScan scan;
  scan.largest = largest;
  scan.valid = invalid == 0;
  scan.positive = positive != 0;
  scan.zero_draw = zero_draw != 0;
  return scan;
}

}  // namespace
}  // namespace nco::model::kernels
