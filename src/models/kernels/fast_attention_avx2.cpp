// fast_attention.h's glimpse and pointer for AVX2 + FMA CPUs (Intel's client CPUs since Alder
// Lake, AMD's before Zen 4): the same algorithm as the AVX-512 unit (fast_attention.cpp), at half
// the vector width (one 8-float register is half a head of d = 16), in 16 vector registers instead
// of 32 (so smaller tiles), with the masked loads, stores and reductions AVX-512 has in hardware
// written out. The same function to float round-off as the official path, not the same bits as
// the AVX-512 kernels either (sums run in another order), except the glimpse's backward, which
// both units share (glimpse_backward_impl.h) and which gives the same bits in both.
//
// Compiled for AVX2 + FMA alone, with no torch header; the same rule as the AVX-512 unit holds:
// no inline or template code of shared headers (tests/lint/kernel_unit_symbols.sh).
#include "models/kernels/fast_attention.h"

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>

#include <cmath>
#endif

namespace nco::model::kernels {

#if defined(__AVX2__) && defined(__FMA__)

namespace {

constexpr int64_t kLanes = 8;
constexpr int64_t kHead = 16;  // the glimpse's head width: two registers
// A tile of the scores is kRows query rows by kTiles registers of 8 nodes: 8 accumulators, the
// tile's key registers and a broadcast within the 16 vector registers.
constexpr int kRows = 4;
constexpr int kTiles = 2;

inline int64_t min64(int64_t a, int64_t b) { return a < b ? a : b; }

// Lanes [0, n) of a register set (n in 0..8), as the mask operand of maskload / maskstore.
inline __m256i first_lanes(int64_t n) {
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(n)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
}

inline float horizontal_sum(__m256 v) {
  __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  s = _mm_add_ss(s, _mm_shuffle_ps(s, s, 1));
  return _mm_cvtss_f32(s);
}

inline float horizontal_max(__m256 v) {
  __m128 s = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  s = _mm_max_ps(s, _mm_movehl_ps(s, s));
  s = _mm_max_ss(s, _mm_shuffle_ps(s, s, 1));
  return _mm_cvtss_f32(s);
}

// e^x as the AVX-512 unit computes it: 2^n e^r, n = round(x log2 e), r exact to float (ln 2 in
// two parts), e^r by its degree-6 Taylor polynomial; 2^n built in the exponent bits (n stays in
// [-126, 127] after the clamp to [-87, 88]). Exactly 0 below -87 (so -inf gives 0); NaN stays NaN.
inline __m256 exp8(__m256 x) {
  const __m256 low = _mm256_set1_ps(-87.0f);
  const __m256 representable = _mm256_cmp_ps(x, low, _CMP_NLT_UQ);
  x = _mm256_min_ps(_mm256_set1_ps(88.0f), _mm256_max_ps(low, x));
  const __m256 n = _mm256_round_ps(_mm256_mul_ps(x, _mm256_set1_ps(1.44269504088896341f)),
                                   _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256 r = _mm256_fnmadd_ps(n, _mm256_set1_ps(0.693145751953125f), x);
  r = _mm256_fnmadd_ps(n, _mm256_set1_ps(1.428606765330187e-06f), r);
  __m256 p = _mm256_set1_ps(1.0f / 720.0f);
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 120.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 24.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 6.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(0.5f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f));
  const __m256i bits = _mm256_slli_epi32(_mm256_add_epi32(_mm256_cvtps_epi32(n), _mm256_set1_epi32(127)), 23);
  return _mm256_and_ps(representable, _mm256_mul_ps(p, _mm256_castsi256_ps(bits)));
}

inline __m256 tanh8(__m256 x) {
  const __m256 one = _mm256_set1_ps(1.0f);
  const __m256 e = exp8(_mm256_add_ps(x, x));
  return _mm256_sub_ps(one, _mm256_div_ps(_mm256_set1_ps(2.0f), _mm256_add_ps(e, one)));
}

// Which lanes of node register t hold nodes (the last register of a row may be partial).
struct Columns {
  int64_t width, registers;
  __m256i full, tail;
  explicit Columns(int64_t w)
      : width(w), registers((w + kLanes - 1) / kLanes), full(first_lanes(kLanes)),
        tail(first_lanes(w % kLanes == 0 ? kLanes : w % kLanes)) {}
  __m256i lanes(int64_t t) const { return t == registers - 1 ? tail : full; }
};

// rows[r][0:depth] . keys[0:depth, node register t0 + c] for the block's rows and Tiles registers,
// kept in registers, then handed to finish(r, t, lanes, acc); lanes beyond the width are 0.
template <int Tiles, typename Finish>
inline void score_tile(const float* const* rows, int64_t depth, const float* keys, int64_t keys_stride, const Columns& cols,
                       int64_t t0, Finish& finish) {
  __m256i lanes[Tiles];
#pragma GCC unroll 8
  for (int c = 0; c < Tiles; ++c) lanes[c] = cols.lanes(t0 + c);
  __m256 acc[kRows][Tiles];
#pragma GCC unroll 8
  for (int r = 0; r < kRows; ++r) {
#pragma GCC unroll 8
    for (int c = 0; c < Tiles; ++c) acc[r][c] = _mm256_setzero_ps();
  }
  for (int64_t k = 0; k < depth; ++k) {
    const float* key_row = keys + k * keys_stride + t0 * kLanes;
    __m256 key[Tiles];
#pragma GCC unroll 8
    for (int c = 0; c < Tiles; ++c) key[c] = _mm256_maskload_ps(key_row + c * kLanes, lanes[c]);
#pragma GCC unroll 8
    for (int r = 0; r < kRows; ++r) {
      const __m256 x = _mm256_broadcast_ss(rows[r] + k);
#pragma GCC unroll 8
      for (int c = 0; c < Tiles; ++c) acc[r][c] = _mm256_fmadd_ps(x, key[c], acc[r][c]);
    }
  }
#pragma GCC unroll 8
  for (int r = 0; r < kRows; ++r) {
#pragma GCC unroll 8
    for (int c = 0; c < Tiles; ++c) finish(r, t0 + c, lanes[c], acc[r][c]);
  }
}

template <typename Finish>
void score_block(const float* const* rows, int64_t depth, const float* keys, int64_t keys_stride, const Columns& cols,
                 Finish&& finish) {
  int64_t t0 = 0;
  for (; t0 + kTiles <= cols.registers; t0 += kTiles) score_tile<kTiles>(rows, depth, keys, keys_stride, cols, t0, finish);
  if (cols.registers - t0 == 1) score_tile<1>(rows, depth, keys, keys_stride, cols, t0, finish);
}

// In place over a row of `width` logits: e^(x - max) and their sum; returns 1 / sum.
inline float exponentiate_row(float* row, const Columns& cols, __m256 row_max) {
  const __m256 max = _mm256_set1_ps(horizontal_max(row_max));
  __m256 sum = _mm256_setzero_ps();
  for (int64_t t = 0; t < cols.registers; ++t) {
    const __m256i lanes = cols.lanes(t);
    const __m256 e = exp8(_mm256_sub_ps(_mm256_maskload_ps(row + t * kLanes, lanes), max));
    _mm256_maskstore_ps(row + t * kLanes, lanes, e);
    sum = _mm256_add_ps(sum, _mm256_and_ps(e, _mm256_castsi256_ps(lanes)));
  }
  return 1.0f / horizontal_sum(sum);
}

// The mask's register t of a row, -inf in the lanes beyond the width.
inline __m256 mask_register(const float* row, int64_t t, __m256i lanes) {
  return _mm256_blendv_ps(_mm256_set1_ps(-INFINITY), _mm256_maskload_ps(row + t * kLanes, lanes), _mm256_castsi256_ps(lanes));
}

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
  const __m256 inverse_scale = _mm256_set1_ps(0.25f);  // 1 / sqrt(16), exact
  for (int64_t h = 0; h < heads; ++h) {
    const float* k = keys_t + h * kHead * width;
    const float* v = values + h * width * kHead;
    for (int64_t p0 = 0; p0 < rows; p0 += kRows) {
      const int64_t valid = min64(kRows, rows - p0);
      const float* q_rows[kRows];
      const float* mask_rows[kRows];
      block_rows(q + h * q_head_stride + p0 * q_row_stride, q_row_stride, valid, q_rows);
      block_rows(mask + p0 * width, width, valid, mask_rows);
      __m256 row_max[kRows];
#pragma GCC unroll 8
      for (auto& m : row_max) m = _mm256_set1_ps(-INFINITY);
      score_block(q_rows, kHead, k, width, cols, [&](int r, int64_t t, __m256i lanes, __m256 acc) {
        const __m256 s = _mm256_fmadd_ps(acc, inverse_scale, mask_register(mask_rows[r], t, lanes));
        _mm256_storeu_ps(w + r * padded + t * kLanes, s);
        row_max[r] = _mm256_max_ps(row_max[r], s);
      });
      float inverse_sum[kRows];
#pragma GCC unroll 8
      for (int r = 0; r < kRows; ++r) inverse_sum[r] = exponentiate_row(w + r * padded, cols, row_max[r]);
      // The output, unless only the weights are asked for (a backward recomputing them).
      if (out != nullptr) {
        // Values: the unnormalised weights times each node's 16 values (two registers), normalised
        // at the end; 8 independent accumulator chains.
        __m256 acc[kRows][2];
  #pragma GCC unroll 8
        for (auto& a : acc) a[0] = a[1] = _mm256_setzero_ps();
        for (int64_t j = 0; j < width; ++j) {
          const __m256 v0 = _mm256_loadu_ps(v + j * kHead), v1 = _mm256_loadu_ps(v + j * kHead + kLanes);
  #pragma GCC unroll 8
          for (int r = 0; r < kRows; ++r) {
            const __m256 weight = _mm256_broadcast_ss(w + r * padded + j);
            acc[r][0] = _mm256_fmadd_ps(weight, v0, acc[r][0]);
            acc[r][1] = _mm256_fmadd_ps(weight, v1, acc[r][1]);
          }
        }
        for (int64_t r = 0; r < valid; ++r) {
          const __m256 inverse = _mm256_set1_ps(inverse_sum[r]);
          float* o = out + (p0 + r) * heads * kHead + h * kHead;
          _mm256_storeu_ps(o, _mm256_mul_ps(acc[r][0], inverse));
          _mm256_storeu_ps(o + kLanes, _mm256_mul_ps(acc[r][1], inverse));
        }
      }
      // Training keeps the normalised weights for the backward: (heads, rows, weights_stride),
      // padded rows zero beyond the width (the block's lanes there hold -inf scores).
      if (weights != nullptr) {
        const bool pad = weights_stride != width;
        for (int64_t r = 0; r < valid; ++r) {
          const __m256 inverse = _mm256_set1_ps(inverse_sum[r]);
          float* row = weights + (h * rows + p0 + r) * weights_stride;
          for (int64_t t = 0; t < cols.registers; ++t) {
            const __m256i lanes = cols.lanes(t);
            const __m256 x = _mm256_mul_ps(_mm256_loadu_ps(w + r * padded + t * kLanes), inverse);
            if (pad) {
              _mm256_storeu_ps(row + t * kLanes, _mm256_and_ps(x, _mm256_castsi256_ps(lanes)));
            } else {
              _mm256_maskstore_ps(row + t * kLanes, lanes, x);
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
  const __m256 inverse_scale = _mm256_set1_ps(1.0f / std::sqrt(static_cast<float>(d)));
  const __m256 clip_v = _mm256_set1_ps(clip);
  for (int64_t p0 = 0; p0 < rows; p0 += kRows) {
    const int64_t valid = min64(kRows, rows - p0);
    const float* state_rows[kRows];
    block_rows(state + p0 * d, d, valid, state_rows);
    __m256 row_max[kRows];
#pragma GCC unroll 8
    for (auto& m : row_max) m = _mm256_set1_ps(-INFINITY);
    score_block(state_rows, d, keys, keys_stride, cols, [&](int r, int64_t t, __m256i lanes, __m256 acc) {
      if (r >= valid) return;
      if (node_bias != nullptr) acc = _mm256_add_ps(acc, _mm256_maskload_ps(node_bias + t * kLanes, lanes));
      const __m256 m = mask_register(mask + (p0 + r) * width, t, lanes);
      const __m256 th = tanh8(_mm256_mul_ps(acc, inverse_scale));
      if (tanh_out != nullptr) _mm256_maskstore_ps(tanh_out + (p0 + r) * width + t * kLanes, lanes, th);
      const __m256 logit = _mm256_fmadd_ps(clip_v, th, m);
      _mm256_maskstore_ps(probs + (p0 + r) * width + t * kLanes, lanes, logit);
      row_max[r] = _mm256_max_ps(row_max[r], logit);
    });
    for (int64_t r = 0; r < valid; ++r) {
      float* row = probs + (p0 + r) * width;
      const __m256 inverse = _mm256_set1_ps(exponentiate_row(row, cols, row_max[r]));
      for (int64_t t = 0; t < cols.registers; ++t) {
        const __m256i lanes = cols.lanes(t);
        _mm256_maskstore_ps(row + t * kLanes, lanes, _mm256_mul_ps(_mm256_maskload_ps(row + t * kLanes, lanes), inverse));
      }
    }
  }
}

void pointer_backward(const float* probs, const float* tanh, const float* grad, int64_t rows, int64_t width, float clip,
                      int64_t d, float* grad_scores) {
  const Columns cols(width);
  const __m256 factor = _mm256_set1_ps(clip / std::sqrt(static_cast<float>(d)));
  const __m256 one = _mm256_set1_ps(1.0f);
  for (int64_t p = 0; p < rows; ++p) {
    const float* pr = probs + p * width;
    const float* t = tanh + p * width;
    const float* g = grad + p * width;
    float* out = grad_scores + p * width;
    __m256 sum = _mm256_setzero_ps();
    for (int64_t j = 0; j < cols.registers; ++j) {
      const __m256i lanes = cols.lanes(j);
      sum = _mm256_fmadd_ps(_mm256_maskload_ps(g + j * kLanes, lanes), _mm256_maskload_ps(pr + j * kLanes, lanes), sum);
    }
    const __m256 total = _mm256_set1_ps(horizontal_sum(sum));
    for (int64_t j = 0; j < cols.registers; ++j) {
      const __m256i lanes = cols.lanes(j);
      const __m256 tj = _mm256_maskload_ps(t + j * kLanes, lanes);
      const __m256 dlogit = _mm256_mul_ps(_mm256_sub_ps(_mm256_maskload_ps(g + j * kLanes, lanes), total),
                                          _mm256_maskload_ps(pr + j * kLanes, lanes));
      _mm256_maskstore_ps(out + j * kLanes, lanes, _mm256_mul_ps(_mm256_mul_ps(dlogit, factor), _mm256_fnmadd_ps(tj, tj, one)));
    }
  }
}

// The glimpse backward: the AVX-512 unit's code at this width (the same bits as there).
#define NCO_KERNEL_UNIT
#include "models/kernels/glimpse_backward_impl.h"

const FastAttentionKernels kAvx2{glimpse_workspace, glimpse, pointer, pointer_backward, glimpse_backward_workspace,
                                 glimpse_weights_stride, glimpse_backward};

}  // namespace

const FastAttentionKernels* avx2_fast_attention() { return &kAvx2; }

#else

const FastAttentionKernels* avx2_fast_attention() { return nullptr; }

#endif

}  // namespace nco::model::kernels
