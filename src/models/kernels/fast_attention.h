// The decoder's glimpse and pointer in nco's own arithmetic: one fused pass per block of query
// rows, AVX-512 throughout (one 16-float register is one head of d = 16), instead of the official
// code's operations at the official code's bits (masked_softmax.h, blocked_decoder.h).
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
// This file is compiled for AVX-512 alone and includes no torch headers; fast_attention_supported()
// says whether this build and this CPU run it.
#pragma once

#include <cstdint>

namespace nco::model::kernels {

/// Whether the kernels are built and the active instruction set (cpu_isa.h) is AVX-512 (F, DQ).
bool fast_attention_supported();

/// One instance's glimpse over `width` nodes with `heads` heads of 16: for every row p and head h,
///   out[p, h*16 : h*16+16] = softmax(q[h, p] . keys_t[h] / 4 + mask[p]) . values[h]
/// q: head h, row p at q + h * q_head_stride + p * q_row_stride (16 contiguous floats);
/// keys_t (heads, 16, width), values (heads, width, 16), mask (rows, width) additive (0 / -inf,
/// or any finite bias), all contiguous; out (rows, heads * 16) contiguous.
/// `workspace` holds fast_glimpse_workspace(width) floats (the caller's, so that this AVX-512 unit
/// allocates nothing).
void fast_glimpse(const float* q, int64_t q_head_stride, int64_t q_row_stride, const float* keys_t, const float* values,
                  const float* mask, int64_t heads, int64_t rows, int64_t width, float* workspace, float* out);
/// The floats of fast_glimpse's workspace for `width` nodes.
int64_t fast_glimpse_workspace(int64_t width);

/// One instance's pointer probabilities:
///   probs[p] = softmax(clip * tanh((state[p] . keys + node_bias) / sqrt(d)) + mask[p])
/// state (rows, d) contiguous, d a multiple of 16; keys (d, width) with rows `keys_stride` apart;
/// node_bias (width) or null; mask (rows, width) additive; probs (rows, width) contiguous.
void fast_pointer(const float* state, int64_t rows, int64_t d, const float* keys, int64_t keys_stride, const float* node_bias,
                  const float* mask, int64_t width, float clip, float* probs);

}  // namespace nco::model::kernels
