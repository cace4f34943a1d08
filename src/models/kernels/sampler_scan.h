// The first pass of the one-pass sampler (models/row_sampler.h) over one row: the draws from the
// engine's state words, an approximate quotient p / q for every draw and the row's largest, plus
// the checks torch's multinomial makes.
// Vector code without torch headers, one unit per instruction set (cpu_isa.h), all computing the
// same formula (sampler_scan_impl.h); the approximation only decides which quotients the sampler
// computes exactly, so the instruction set never changes a draw.
#pragma once

#include <cstdint>

#include "models/kernels/cpu_isa.h"

namespace nco::model::kernels {

struct RowScan {
  double largest = 0.0;    ///< the largest approximate quotient (0 where every p or draw is 0)
  bool valid = true;       ///< every p finite and >= 0
  bool positive = false;   ///< some p > 0
  bool zero_draw = false;  ///< some draw's bits are 0 (an exact q of -0: handled element by element)
};

/// From a row's 2 m untempered Mersenne-twister state words (the engine's next outputs before
/// its output function): bits[j], the low 53 bits of draw j's 64-bit word (torch's double), and
/// approx[j] = p[j] / approximate_exponential(bits[j]) where p[j] > 0 and bits[j] != 0, else 0.
using ScanRow = RowScan (*)(const float* p, const uint32_t* words, uint64_t* bits, double* approx, int64_t m);

/// The scan for active_isa(): AVX-512 or AVX2; nullptr where neither is built or allowed (the
/// sampler then leaves the draw to torch).
ScanRow sampler_scan();

/// The scan of one instruction set; nullptr where this CPU or this build lacks it, and for
/// Isa::Portable (a baseline build of the loop is slower than torch's draw).
ScanRow sampler_scan(Isa isa);

/// -log(1 - u) for u = bits * 2^-53, bits in [1, 2^53), within a relative error of 1.7e-6
/// (the derivation is in sampler_scan_impl.h), as every unit computes it.
double approximate_exponential(uint64_t bits);

ScanRow avx512_sampler_scan();  ///< nullptr where the build has no AVX-512 unit
ScanRow avx2_sampler_scan();    ///< nullptr where the build has no AVX2 unit

}  // namespace nco::model::kernels
