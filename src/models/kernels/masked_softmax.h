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

/// The pointer's probabilities from its raw products, in place over `instances` x `rows` rows:
/// x <- x + the instance's bias row (where `bias`, instances x width, is given), t = tanh(x / scale)
/// (copied to `tanh_out` where given: what the backward keeps), then softmax(clip * t + mask), each
/// operation rounded as torch's separate `+`, `/`, `tanh`, `*`, `+` and softmax round it.
void pointer_softmax_saving(float* scores, float* tanh_out, const float* mask, const float* bias, int64_t instances,
                            int64_t rows, int64_t width, float scale, float clip);

/// The pointer of a mixture of expert combines folded into the keys (decoder.h), over `rows` rows:
/// x = sum over the experts e of per_expert[e] * gates[e] (per_expert rows x experts x width,
/// gates rows x experts, each row's gates zero but for at most two), then as
/// pointer_softmax_saving without a bias, into probs (rows x width) and, where given, tanh_out.
/// The bits of torch's (per_expert * gates).sum over the experts followed by the pointer's
/// operations, as long as no row has more than two nonzero gates.
void mixture_pointer_softmax_saving(const float* per_expert, const float* gates, int64_t experts, float* probs,
                                    float* tanh_out, const float* mask, int64_t rows, int64_t width, float scale,
                                    float clip);

/// The pointer's backward from its kept tanh t and the probabilities' gradient g, row by row:
/// p = softmax(clip * t masked), torch's softmax backward p * ... as (g - sum(g p)) * p, then
/// ((. * clip) * (1 - t t)) / scale, each rounded as torch's separate operations round it, into
/// grad_scores. The mask is `allowed` (bytes, nonzero where allowed, -inf elsewhere) or, where that
/// is null, `additive` (0 / -inf, added). `scratch`: `width` floats. `contracted_sum`: the sum of
/// g p with its products fused into the running sum (fused multiply-adds), as a LibTorch compiled
/// with floating-point contraction computes it; which one this process's torch does is probed.
void pointer_softmax_backward(const float* tanh, const uint8_t* allowed, const float* additive, const float* grad,
                              float* grad_scores, float* scratch, int64_t rows, int64_t width, float scale, float clip,
                              bool contracted_sum);

}  // namespace nco::model::kernels
