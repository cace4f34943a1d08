// The decoder's glimpse and pointer in nco's own arithmetic: one fused pass per block of query
// rows, in vector registers throughout (AVX-512: one 16-float register is one head of d = 16;
// AVX2: two 8-float registers), instead of the official code's operations at the official code's
// bits (masked_softmax.h, blocked_decoder.h).
//
// Why a second arithmetic: at the official bits the decoder is bound by OpenBLAS's AVX2 kernels on
// the glimpse's thin products (16 deep, or 16 wide) and by SLEEF's exp/tanh at one rounding per
// torch operation; at N = 1000 that is most of a 5-minute instance. Here the scores, the mask, the
// softmax and the values product of a block of rows never leave the cache, the products run at the
// full vector width, exp and tanh are short polynomials, and the softmax's normalisation is applied
// to the block's 16 outputs per head instead of to every weight. The results are the same function
// to float round-off (about 1e-6 relative; tests/models/test_fast_attention.cpp measures it), not the
// same bits: a near-tie between two nodes may therefore resolve the other way. Masked nodes get
// exactly zero weight and probability, as on the official path.
//
// Each implementation is compiled for its instruction set alone and includes no torch headers;
// fast_attention_kernels() says which this build and this CPU run.
#pragma once

#include <cstdint>

#include "models/kernels/cpu_isa.h"

namespace nco::model::kernels {

/// One implementation of the two kernels, for one instruction set.
///
/// glimpse: one instance's glimpse over `width` nodes with `heads` heads of 16: for every row p
/// and head h,
///   out[p, h*16 : h*16+16] = softmax(q[h, p] . keys_t[h] / 4 + mask[p]) . values[h]
/// q: head h, row p at q + h * q_head_stride + p * q_row_stride (16 contiguous floats); keys_t
/// (heads, 16, width), values (heads, width, 16), mask (rows, width) additive (0 / -inf, or any
/// finite bias), all contiguous; out (rows, heads * 16) contiguous, or null where only the weights
/// are asked for (a backward recomputing them: the same weights, without the values product). `workspace` holds
/// glimpse_workspace(width) floats (the caller's, so that the kernel units allocate nothing).
/// `weights`, where not null, receives the attention weights softmax(q . keys_t / 4 + mask),
/// (heads, rows, weights_stride): what training keeps for the backward. weights_stride is the
/// width (contiguous rows) or glimpse_weights_stride(width), the backward's own padded row, whose
/// floats beyond the width are then written 0 so that the backward reads the rows in place.
///
/// pointer: one instance's pointer probabilities
///   probs[p] = softmax(clip * tanh((state[p] . keys + node_bias) / sqrt(d)) + mask[p])
/// state (rows, d) contiguous, d a multiple of 16; keys (d, width) with rows `keys_stride` apart;
/// node_bias (width) or null; mask (rows, width) additive; probs (rows, width) contiguous.
/// `tanh_out`, where not null, receives tanh((state[p] . keys + node_bias) / sqrt(d)), (rows,
/// width) contiguous: what training's fast pointer keeps for its backward (train.fast_pointer).
///
/// pointer_backward: the gradient of the pointer's scores (state . keys + node_bias, before the
/// division by sqrt(d)) from the forward's probabilities and tanh (rows, width) and the
/// probabilities' gradient grad (rows, width), all contiguous:
///   grad_scores[p] = (grad[p] - sum_j grad[p, j] probs[p, j]) probs[p] clip (1 - tanh[p]^2) / sqrt(d)
/// (softmax's and tanh's derivatives; a masked node has probability exactly 0, so its gradient is 0).
///
/// glimpse_backward: the glimpse's gradients for one instance from the forward's attention weights
/// (heads, rows, weights_stride) and the output's gradient grad_out (rows, heads * 16)
/// contiguous; q as for glimpse, the keys node by node (heads, width, 16) and the values
/// transposed (heads, 16, width), both contiguous: the layouts its products read. Weights rows of
/// glimpse_weights_stride(width) floats, zero beyond the width (as glimpse writes them), are read
/// in place; contiguous ones (weights_stride = width) are first copied into padded rows, the same
/// bits. Writes grad_q (rows, heads, 16), the layout of the query the heads were cut from, and
/// grad_keys_t and grad_values_t (heads, 16, width), all contiguous; `workspace` holds
/// glimpse_backward_workspace(rows, width) floats. Both units have it, from one source
/// (glimpse_backward_impl.h), with the same bits; null only in a unit built without it.
struct FastAttentionKernels {
  int64_t (*glimpse_workspace)(int64_t width);
  void (*glimpse)(const float* q, int64_t q_head_stride, int64_t q_row_stride, const float* keys_t, const float* values,
                  const float* mask, int64_t heads, int64_t rows, int64_t width, float* workspace, float* out,
                  float* weights, int64_t weights_stride);
  void (*pointer)(const float* state, int64_t rows, int64_t d, const float* keys, int64_t keys_stride, const float* node_bias,
                  const float* mask, int64_t width, float clip, float* probs, float* tanh_out);
  void (*pointer_backward)(const float* probs, const float* tanh, const float* grad, int64_t rows, int64_t width, float clip,
                           int64_t d, float* grad_scores);
  int64_t (*glimpse_backward_workspace)(int64_t rows, int64_t width);
  int64_t (*glimpse_weights_stride)(int64_t width);
  void (*glimpse_backward)(const float* q, int64_t q_head_stride, int64_t q_row_stride, const float* keys,
                           const float* values_t, const float* weights, int64_t weights_stride, const float* grad_out,
                           int64_t heads, int64_t rows, int64_t width, float* workspace, float* grad_q, float* grad_keys_t,
                           float* grad_values_t);
};

/// Each instruction set's kernels (fast_attention.cpp: AVX-512 F + DQ; fast_attention_avx2.cpp:
/// AVX2 + FMA), or null where this build lacks them. They do not check the CPU.
const FastAttentionKernels* avx512_fast_attention();
const FastAttentionKernels* avx2_fast_attention();

/// The kernels of `isa` where this build has them and this CPU runs them; null otherwise (and for
/// Isa::Portable, which has none of nco's kernels).
const FastAttentionKernels* fast_attention_kernels(Isa isa);
/// fast_attention_kernels(active_isa()): what eval.fast_attention runs (cpu_isa.h, NCO_ISA).
const FastAttentionKernels* active_fast_attention();

}  // namespace nco::model::kernels
