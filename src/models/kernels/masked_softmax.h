// The glimpse's scores to attention weights in one pass per row, while the row is in cache:
//   x <- x / scale + mask, then softmax over the row,
// with the vector operations ATen's own CPU kernels use for `div_`, `add_` and the last-dimension
// softmax (AVX2 `Vectorized<float>`, SLEEF's exp, the same reductions in the same order), so the
// bits are torch's. This file is compiled for AVX2 alone and includes no torch headers beyond the
// vector ones; masked_softmax_matches_torch() (glimpse.cpp) checks on a probe at first use that
// this process's torch gives the same bits before the glimpse relies on it.
#pragma once

#include <cstdint>

namespace nco::model::kernels {

/// Whether this build and this CPU can run the kernel at all (compiled for AVX2, CPU has AVX2/FMA).
bool masked_softmax_supported();

/// scores (B, H, P, M) contiguous, mask (B, P, M) contiguous (shared by the heads): in place,
/// every row becomes softmax(row / scale + mask row).
void masked_softmax(float* scores, const float* mask, int64_t batch, int64_t heads, int64_t rows, int64_t width, float scale);

}  // namespace nco::model::kernels
