#include "models/kernels/fast_attention.h"

#if defined(__AVX512F__) && defined(__AVX512DQ__)
#include <immintrin.h>

#include <cmath>
#endif

namespace nco::model::kernels {

#if defined(__AVX512F__) && defined(__AVX512DQ__)

namespace {

constexpr int64_t kLanes = 16;

// This file is compiled for AVX-512: it must not instantiate inline or template code of shared
// headers (std::min, std::vector, ...), whose out-of-line copy the linker may keep for the whole
// program, AVX-512 instructions and all (tests/lint/avx512_unit_symbols.sh checks the object).
inline int64_t min64(int64_t a, int64_t b) { return a < b ? a : b; }
// A tile of the scores is kRows query rows by kTiles registers of 16 nodes: 24 accumulators, the
// tile's key registers and a broadcast in the 32 vector registers. Each key register loaded feeds
// kRows products, each broadcast kTiles.
constexpr int kRows = 8;
constexpr int kTiles = 3;

// e^x = 2^n e^r with n = round(x log2(e)) and |r| <= ln(2) / 2 (ln 2 in two parts, so that r is
// exact to float), e^r by its Taylor polynomial of degree 6 (truncation below 2e-7 relative).
// Below -87, where e^x is under FLT_MIN, the result is exactly 0 (so a -inf score gives a weight
// of exactly 0, as on the official path); NaN stays NaN (max/min return their second operand
// when either is NaN).
inline __m512 exp16(__m512 x) {
  const __m512 low = _mm512_set1_ps(-87.0f);
  const __mmask16 representable = _mm512_cmp_ps_mask(x, low, _CMP_NLT_UQ);
  x = _mm512_min_ps(_mm512_set1_ps(88.0f), _mm512_max_ps(low, x));
  const __m512 n = _mm512_roundscale_ps(_mm512_mul_ps(x, _mm512_set1_ps(1.44269504088896341f)),
                                        _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m512 r = _mm512_fnmadd_ps(n, _mm512_set1_ps(0.693145751953125f), x);
  r = _mm512_fnmadd_ps(n, _mm512_set1_ps(1.428606765330187e-06f), r);
  __m512 p = _mm512_set1_ps(1.0f / 720.0f);
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.0f / 120.0f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.0f / 24.0f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.0f / 6.0f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(0.5f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.0f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.0f));
  return _mm512_maskz_mov_ps(representable, _mm512_scalef_ps(p, n));
}

// tanh x = 1 - 2 / (e^{2x} + 1): exactly +-1 where it saturates, about 1e-7 absolute near 0.
inline __m512 tanh16(__m512 x) {
  const __m512 one = _mm512_set1_ps(1.0f);
  const __m512 e = exp16(_mm512_add_ps(x, x));
  return _mm512_sub_ps(one, _mm512_div_ps(_mm512_set1_ps(2.0f), _mm512_add_ps(e, one)));
}

// Which lanes of node register t hold nodes (the last register of a row may be partial).
struct Columns {
  int64_t width, registers;
  __mmask16 tail;
  explicit Columns(int64_t w)
      : width(w),
        registers((w + kLanes - 1) / kLanes),
        tail(static_cast<__mmask16>(w % kLanes == 0 ? 0xFFFF : (1u << (w % kLanes)) - 1)) {}
  __mmask16 lanes(int64_t t) const { return t == registers - 1 ? tail : static_cast<__mmask16>(0xFFFF); }
};

// One tile of the scores, rows[r][0:depth] . keys[0:depth, node register t0 + c] for the block's
// rows r and Tiles registers c, kept in registers (every loop here has compile-time bounds and
// unrolls), then handed to finish(r, t, lanes, acc) register by register. keys (depth, width),
// rows keys_stride apart; lanes beyond the width are 0.
template <int Tiles, typename Finish>
inline void score_tile(const float* const* rows, int64_t depth, const float* keys, int64_t keys_stride, const Columns& cols,
                       int64_t t0, Finish& finish) {
  __mmask16 lanes[Tiles];
#pragma GCC unroll 8
  for (int c = 0; c < Tiles; ++c) lanes[c] = cols.lanes(t0 + c);
  __m512 acc[kRows][Tiles];
#pragma GCC unroll 8
  for (int r = 0; r < kRows; ++r) {
#pragma GCC unroll 8
    for (int c = 0; c < Tiles; ++c) acc[r][c] = _mm512_setzero_ps();
  }
  for (int64_t k = 0; k < depth; ++k) {
    const float* key_row = keys + k * keys_stride + t0 * kLanes;
    __m512 key[Tiles];
#pragma GCC unroll 8
    for (int c = 0; c < Tiles; ++c) key[c] = _mm512_maskz_loadu_ps(lanes[c], key_row + c * kLanes);
#pragma GCC unroll 8
    for (int r = 0; r < kRows; ++r) {
      const __m512 x = _mm512_set1_ps(rows[r][k]);
#pragma GCC unroll 8
      for (int c = 0; c < Tiles; ++c) acc[r][c] = _mm512_fmadd_ps(x, key[c], acc[r][c]);
    }
  }
#pragma GCC unroll 8
  for (int r = 0; r < kRows; ++r) {
#pragma GCC unroll 8
    for (int c = 0; c < Tiles; ++c) finish(r, t0 + c, lanes[c], acc[r][c]);
  }
}

// Every tile of a block's scores: finish(r, t, lanes, acc) turns each register of raw products
// into what the block keeps (the caller's scale, mask and store).
template <typename Finish>
void score_block(const float* const* rows, int64_t depth, const float* keys, int64_t keys_stride, const Columns& cols,
                 Finish&& finish) {
  int64_t t0 = 0;
  for (; t0 + kTiles <= cols.registers; t0 += kTiles) score_tile<kTiles>(rows, depth, keys, keys_stride, cols, t0, finish);
  if (cols.registers - t0 == 2) score_tile<2>(rows, depth, keys, keys_stride, cols, t0, finish);
  if (cols.registers - t0 == 1) score_tile<1>(rows, depth, keys, keys_stride, cols, t0, finish);
}

// In place over a row of `width` logits: e^(x - max) and their sum; returns 1 / sum.
inline float exponentiate_row(float* row, const Columns& cols, __m512 row_max) {
  const __m512 max = _mm512_set1_ps(_mm512_reduce_max_ps(row_max));
  __m512 sum = _mm512_setzero_ps();
  for (int64_t t = 0; t < cols.registers; ++t) {
    const __mmask16 lanes = cols.lanes(t);
    const __m512 e = exp16(_mm512_sub_ps(_mm512_maskz_loadu_ps(lanes, row + t * kLanes), max));
    _mm512_mask_storeu_ps(row + t * kLanes, lanes, e);
    sum = _mm512_add_ps(sum, _mm512_maskz_mov_ps(lanes, e));
  }
  return 1.0f / _mm512_reduce_add_ps(sum);
}

// The block's query rows: the last block repeats its last row (computed, never stored).
void block_rows(const float* first, int64_t stride, int64_t valid, const float* (&rows)[kRows]) {
  #pragma GCC unroll 8
  for (int r = 0; r < kRows; ++r) rows[r] = first + min64(r, valid - 1) * stride;
}

int64_t glimpse_workspace(int64_t width) { return kRows * Columns(width).registers * kLanes; }

void glimpse(const float* q, int64_t q_head_stride, int64_t q_row_stride, const float* keys_t, const float* values,
                  const float* mask, int64_t heads, int64_t rows, int64_t width, float* workspace, float* out, float* weights,
                  int64_t weights_stride) {
  const Columns cols(width);
  const int64_t padded = cols.registers * kLanes;
  float* w = workspace;
  const __m512 inverse_scale = _mm512_set1_ps(0.25f);  // 1 / sqrt(16), exact
  const __m512 minus_inf = _mm512_set1_ps(-INFINITY);
  for (int64_t h = 0; h < heads; ++h) {
    const float* k = keys_t + h * kLanes * width;
    const float* v = values + h * width * kLanes;
    for (int64_t p0 = 0; p0 < rows; p0 += kRows) {
      const int64_t valid = min64(kRows, rows - p0);
      const float* q_rows[kRows];
      const float* mask_rows[kRows];
      block_rows(q + h * q_head_stride + p0 * q_row_stride, q_row_stride, valid, q_rows);
      block_rows(mask + p0 * width, width, valid, mask_rows);
      __m512 row_max[kRows];
      #pragma GCC unroll 8
      for (auto& m : row_max) m = minus_inf;
      // Scores: x / 4 + mask, kept in the block's buffer (lanes beyond the width: -inf).
      score_block(q_rows, kLanes, k, width, cols, [&](int r, int64_t t, __mmask16 lanes, __m512 acc) {
        const __m512 m = _mm512_mask_loadu_ps(minus_inf, lanes, mask_rows[r] + t * kLanes);
        const __m512 s = _mm512_fmadd_ps(acc, inverse_scale, m);
        _mm512_storeu_ps(w + r * padded + t * kLanes, s);
        row_max[r] = _mm512_max_ps(row_max[r], s);
      });
      float inverse_sum[kRows];
      #pragma GCC unroll 8
      for (int r = 0; r < kRows; ++r) inverse_sum[r] = exponentiate_row(w + r * padded, cols, row_max[r]);
      // The output, unless only the weights are asked for (a backward recomputing them).
      if (out != nullptr) {
        // Values: the unnormalised weights times each node's 16 values, two accumulators per row
        // (even and odd nodes) to keep 16 independent chains in flight; normalised at the end.
        __m512 acc[kRows][2];
        #pragma GCC unroll 8
        for (auto& a : acc) a[0] = a[1] = _mm512_setzero_ps();
        int64_t j = 0;
        for (; j + 1 < width; j += 2) {
          const __m512 v0 = _mm512_loadu_ps(v + j * kLanes), v1 = _mm512_loadu_ps(v + (j + 1) * kLanes);
          #pragma GCC unroll 8
          for (int r = 0; r < kRows; ++r) {
            acc[r][0] = _mm512_fmadd_ps(_mm512_set1_ps(w[r * padded + j]), v0, acc[r][0]);
            acc[r][1] = _mm512_fmadd_ps(_mm512_set1_ps(w[r * padded + j + 1]), v1, acc[r][1]);
          }
        }
        if (j < width) {
          const __m512 v0 = _mm512_loadu_ps(v + j * kLanes);
          #pragma GCC unroll 8
          for (int r = 0; r < kRows; ++r) acc[r][0] = _mm512_fmadd_ps(_mm512_set1_ps(w[r * padded + j]), v0, acc[r][0]);
        }
        for (int64_t r = 0; r < valid; ++r) {
          const __m512 o = _mm512_mul_ps(_mm512_add_ps(acc[r][0], acc[r][1]), _mm512_set1_ps(inverse_sum[r]));
          _mm512_storeu_ps(out + (p0 + r) * heads * kLanes + h * kLanes, o);
        }
      }
      // Training keeps the normalised weights for the backward: (heads, rows, weights_stride),
      // padded rows zero beyond the width (the block's lanes there hold -inf scores).
      if (weights != nullptr) {
        const bool pad = weights_stride != width;
        for (int64_t r = 0; r < valid; ++r) {
          const __m512 inverse = _mm512_set1_ps(inverse_sum[r]);
          float* row = weights + (h * rows + p0 + r) * weights_stride;
          for (int64_t t = 0; t < cols.registers; ++t) {
            const __mmask16 lanes = cols.lanes(t);
            const __m512 x = _mm512_loadu_ps(w + r * padded + t * kLanes);
            if (pad) {
              _mm512_storeu_ps(row + t * kLanes, _mm512_maskz_mul_ps(lanes, x, inverse));
            } else {
              _mm512_mask_storeu_ps(row + t * kLanes, lanes, _mm512_mul_ps(x, inverse));
            }
          }
          for (int64_t j = pad ? padded : weights_stride; j < weights_stride; ++j) row[j] = 0.0f;
        }
      }
    }
  }
}

void pointer(const float* state, int64_t rows, int64_t d, const float* keys, int64_t keys_stride, const float* node_bias,
                  const float* mask, int64_t width, float clip, float* probs, float* tanh_out) {
  const Columns cols(width);
  const __m512 inverse_scale = _mm512_set1_ps(1.0f / std::sqrt(static_cast<float>(d)));
  const __m512 clip_v = _mm512_set1_ps(clip);
  const __m512 minus_inf = _mm512_set1_ps(-INFINITY);
  for (int64_t p0 = 0; p0 < rows; p0 += kRows) {
    const int64_t valid = min64(kRows, rows - p0);
    const float* state_rows[kRows];
    block_rows(state + p0 * d, d, valid, state_rows);
    __m512 row_max[kRows];
    #pragma GCC unroll 8
    for (auto& m : row_max) m = minus_inf;
    // Logits clip * tanh((x + bias) / sqrt(d)) + mask, straight into the output rows.
    score_block(state_rows, d, keys, keys_stride, cols, [&](int r, int64_t t, __mmask16 lanes, __m512 acc) {
      if (r >= valid) return;
      if (node_bias != nullptr) acc = _mm512_add_ps(acc, _mm512_maskz_loadu_ps(lanes, node_bias + t * kLanes));
      const __m512 m = _mm512_mask_loadu_ps(minus_inf, lanes, mask + (p0 + r) * width + t * kLanes);
      const __m512 th = tanh16(_mm512_mul_ps(acc, inverse_scale));
      if (tanh_out != nullptr) _mm512_mask_storeu_ps(tanh_out + (p0 + r) * width + t * kLanes, lanes, th);
      const __m512 logit = _mm512_fmadd_ps(clip_v, th, m);
      _mm512_mask_storeu_ps(probs + (p0 + r) * width + t * kLanes, lanes, logit);
      row_max[r] = _mm512_max_ps(row_max[r], logit);
    });
    for (int64_t r = 0; r < valid; ++r) {
      float* row = probs + (p0 + r) * width;
      const __m512 inverse = _mm512_set1_ps(exponentiate_row(row, cols, row_max[r]));
      for (int64_t t = 0; t < cols.registers; ++t) {
        const __mmask16 lanes = cols.lanes(t);
        _mm512_mask_storeu_ps(row + t * kLanes, lanes, _mm512_mul_ps(_mm512_maskz_loadu_ps(lanes, row + t * kLanes), inverse));
      }
    }
  }
}

void pointer_backward(const float* probs, const float* tanh, const float* grad, int64_t rows, int64_t width, float clip,
                      int64_t d, float* grad_scores) {
  const Columns cols(width);
  const __m512 factor = _mm512_set1_ps(clip / std::sqrt(static_cast<float>(d)));
  const __m512 one = _mm512_set1_ps(1.0f);
  for (int64_t p = 0; p < rows; ++p) {
    const float* pr = probs + p * width;
    const float* t = tanh + p * width;
    const float* g = grad + p * width;
    float* out = grad_scores + p * width;
    __m512 sum = _mm512_setzero_ps();
    for (int64_t j = 0; j < cols.registers; ++j) {
      const __mmask16 lanes = cols.lanes(j);
      sum = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(lanes, g + j * kLanes), _mm512_maskz_loadu_ps(lanes, pr + j * kLanes), sum);
    }
    const __m512 total = _mm512_set1_ps(_mm512_reduce_add_ps(sum));
    for (int64_t j = 0; j < cols.registers; ++j) {
      const __mmask16 lanes = cols.lanes(j);
      const __m512 tj = _mm512_maskz_loadu_ps(lanes, t + j * kLanes);
      const __m512 dlogit = _mm512_mul_ps(_mm512_sub_ps(_mm512_maskz_loadu_ps(lanes, g + j * kLanes), total),
                                          _mm512_maskz_loadu_ps(lanes, pr + j * kLanes));
      _mm512_mask_storeu_ps(out + j * kLanes, lanes, _mm512_mul_ps(_mm512_mul_ps(dlogit, factor), _mm512_fnmadd_ps(tj, tj, one)));
    }
  }
}

#define NCO_KERNEL_UNIT
#include "models/kernels/glimpse_backward_impl.h"

const FastAttentionKernels kAvx512{glimpse_workspace, glimpse, pointer, pointer_backward, glimpse_backward_workspace,
                                   glimpse_weights_stride, glimpse_backward};

}  // namespace

const FastAttentionKernels* avx512_fast_attention() { return &kAvx512; }

#else

const FastAttentionKernels* avx512_fast_attention() { return nullptr; }

#endif

}  // namespace nco::model::kernels
