// The glimpse's scores to attention weights in one pass per row, while the row is in cache:
//   x <- x / scale + mask, then softmax over the row (and the pointer's likewise, below),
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

/// The pointer's probabilities from its raw products, in place, row by row: every row x (and its
/// mask row) becomes softmax(clip * tanh(x / scale) + mask), each operation rounded as torch's
/// separate `/`, `tanh` (SLEEF's, as ATen's vectorised kernel), `*` and `+` round it.
void pointer_softmax(float* scores, const float* mask, int64_t rows, int64_t width, float scale, float clip);

}  // namespace nco::model::kernels
