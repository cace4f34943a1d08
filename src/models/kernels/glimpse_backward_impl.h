// The glimpse's backward pass for one instance (fast_attention.h, glimpse_backward), written once
// for both vector units: a head of d = 16 is one Vec16, one AVX-512 register, or under AVX2 a pair
// of 8-float registers (below), with smaller register tiles. Each output's sums run over the same
// terms in the same order, with the same fused multiply-adds, at every tile size and vector width,
// so both units give the same bits. Included inside each unit's anonymous namespace: every
// function here has internal linkage (tests/lint/kernel_unit_symbols.sh); nothing from the
// standard library is instantiated either.
//
// Given the forward's attention weights w (rows x width per head) and the output's gradient g,
// per head and query row p (scale 1/4 = 1/sqrt(16), exact):
//   dW[p, j]  = g[p] . values[j]
//   c[p]      = sum_j w[p, j] dW[p, j]
//   dS[p, j]  = w[p, j] (dW[p, j] - c[p]) / 4         (the softmax's backward, then the scale)
//   dq[p]     = sum_j dS[p, j] keys[j]
//   dkeys[j]  = sum_p dS[p, j] q[p],   dvalues[j] = sum_p w[p, j] g[p]
// The official path computes the same sums as four batched products and torch's softmax
// backward. Here a head's operands sit in the workspace padded to whole register tiles, and every
// sum accumulates in registers (the tiles below). Other summation orders: other bits, the same
// function to float round-off.
// (No includes: it is included inside a namespace; int64_t comes with fast_attention.h.)
#pragma once

#if !defined(NCO_KERNEL_UNIT)
#error "glimpse_backward_impl.h belongs to the kernel units compiled for one instruction set"
#endif

#if defined(__AVX512F__)
typedef float Vec16 __attribute__((vector_size(64)));
inline Vec16 load16(const float* p) {
  Vec16 v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
inline void store16(float* p, Vec16 v) { __builtin_memcpy(p, &v, sizeof v); }
// Every lane x: one broadcast from memory. (Vec16{} + x adds +0 to x first, which the compiler
// must keep, since it turns -0 into +0: an addition and a register broadcast per splat, and half
// of the tiles' operands are splats. The results are the same: the sign of a zero factor cannot
// reach a sum of products that starts at +0.)
inline Vec16 splat16(float x) { return Vec16{x, x, x, x, x, x, x, x, x, x, x, x, x, x, x, x}; }
#else
// Under AVX2 GCC keeps a 64-byte vector type in memory, not in two registers (every accumulator
// loaded and stored around each FMA: 10x slower than this pair), so a head is two native 8-float
// vectors. The operators are lane by lane; the compiler contracts a * b + c into one FMA here as
// it does for Vec16 (both units: -ffp-contract=fast, GCC's default).
typedef float Vec8 __attribute__((vector_size(32)));
struct Vec16 {
  Vec8 lo, hi;
};
inline Vec16 operator+(Vec16 a, Vec16 b) { return {a.lo + b.lo, a.hi + b.hi}; }
inline Vec16 operator-(Vec16 a, Vec16 b) { return {a.lo - b.lo, a.hi - b.hi}; }
inline Vec16 operator*(Vec16 a, Vec16 b) { return {a.lo * b.lo, a.hi * b.hi}; }
inline Vec16& operator+=(Vec16& a, Vec16 b) { return a = a + b; }
inline Vec16 load16(const float* p) {
  Vec16 v;
  __builtin_memcpy(&v.lo, p, sizeof v.lo);
  __builtin_memcpy(&v.hi, p + 8, sizeof v.hi);
  return v;
}
inline void store16(float* p, Vec16 v) {
  __builtin_memcpy(p, &v.lo, sizeof v.lo);
  __builtin_memcpy(p + 8, &v.hi, sizeof v.hi);
}
inline Vec16 splat16(float x) {
  const Vec8 v{x, x, x, x, x, x, x, x};
  return {v, v};
}
#endif

constexpr int64_t kBackwardHead = 16;
// Register tiles (AVX-512 has 32 registers; the tile loops are unrolled so that the accumulators
// stay in registers, which -O2 alone does not do): the outer products dkeys^T = q^T dS and dvalues^T =
// g^T W accumulate 8 coordinates x 2 registers of 16 nodes (16 accumulators; 2 vector loads and 8
// broadcasts per 16 FMAs), dq 8 rows at a time (one load of a node's key per 8 FMAs), dW 2 rows by
// 4 registers at a time (each load of the values feeds both rows). Eight independent chains of
// FMAs, not four: a core with two FMA units of 4 cycles' latency keeps both busy only with 8 in
// flight. A row's sums run in the same order whatever the tile, so the tiles do not change bits.
// AVX2 has 16 registers, two per Vec16: tiles of 8 accumulators there.
#if defined(__AVX512F__)
constexpr bool kWideUnit = true;
#else
constexpr bool kWideUnit = false;
#endif
constexpr int kTileCoordinates = kWideUnit ? 8 : 4;
constexpr int kTileBlocks = kWideUnit ? 2 : 1;
constexpr int kDqRows = kWideUnit ? 8 : 4;
constexpr int kDwRows = 2;
constexpr int kDwBlocks = kWideUnit ? 4 : 2;
constexpr int kCRows = kDqRows;
static_assert(kDqRows % kCRows == 0, "the rows of c are summed in groups within the padded rows");

// Nodes padded to whole tiles of kTileBlocks registers; rows to whole groups of kDqRows.
inline int64_t padded_width(int64_t n) {
  const int64_t tile = kTileBlocks * kBackwardHead;
  return (n + tile - 1) / tile * tile;
}
inline int64_t padded_rows(int64_t n) { return (n + kDqRows - 1) / kDqRows * kDqRows; }

// dst[0:wp] = src[0:width] then zeros, in registers: a library memcpy per row (some 400 calls of
// 200 bytes per instance at N = 50) cost a tenth of this function's time, and a select per
// element before that a third.
inline void copy_padded_row(const float* src, int64_t width, int64_t wp, float* dst) {
  int64_t j = 0;
  for (; j + kBackwardHead <= width; j += kBackwardHead) store16(dst + j, load16(src + j));
  for (; j < width; ++j) dst[j] = src[j];
  for (; j < wp; ++j) dst[j] = 0.0f;
}

// The row length of the weights the backward reads in place (the forward writes them so).
int64_t glimpse_weights_stride(int64_t width) { return padded_width(width); }

// Floats of workspace, padded: the values transposed (16 x W), the weights and dS of every row
// (R x W each), one outer product (16 x W) and every row's 16 partial sums of c (R x 16).
int64_t glimpse_backward_workspace(int64_t rows, int64_t width) {
  const int64_t w = padded_width(width), r = padded_rows(rows);
  return kBackwardHead * w + 2 * r * w + kBackwardHead * w + r * kBackwardHead;
}

// out (16 x W) = sum over the rows p of a[p] (16 floats at a + p * a_stride) times b[p] (W floats
// at b + p * W): each tile of kTileCoordinates coordinates by kTileBlocks registers in registers.
void outer_product_rows(const float* a, int64_t a_stride, const float* b, int64_t rows, int64_t wp, float* out) {
  constexpr int64_t d = kBackwardHead;
  for (int64_t b0 = 0; b0 < wp; b0 += kTileBlocks * d) {
    for (int64_t k0 = 0; k0 < d; k0 += kTileCoordinates) {
      Vec16 acc[kTileCoordinates][kTileBlocks] = {};
      for (int64_t p = 0; p < rows; ++p) {
        Vec16 x[kTileBlocks];
        #pragma GCC unroll 16
        for (int t = 0; t < kTileBlocks; ++t) x[t] = load16(b + p * wp + b0 + t * d);
        const float* ap = a + p * a_stride + k0;
        #pragma GCC unroll 16
        for (int c = 0; c < kTileCoordinates; ++c) {
          const Vec16 s = splat16(ap[c]);
          #pragma GCC unroll 16
          for (int t = 0; t < kTileBlocks; ++t) acc[c][t] += s * x[t];
        }
      }
      #pragma GCC unroll 16
      for (int c = 0; c < kTileCoordinates; ++c) {
        #pragma GCC unroll 16
        for (int t = 0; t < kTileBlocks; ++t) store16(out + (k0 + c) * wp + b0 + t * d, acc[c][t]);
      }
    }
  }
}

void glimpse_backward(const float* q, int64_t q_head_stride, int64_t q_row_stride, const float* keys, const float* values_t,
                      const float* weights, int64_t weights_stride, const float* grad_out, int64_t heads, int64_t rows,
                      int64_t width, float* workspace, float* grad_q, float* grad_keys_t, float* grad_values_t) {
  constexpr int64_t d = kBackwardHead;
  const int64_t wp = padded_width(width), blocks = wp / d, rp = padded_rows(rows);
  float* values_tp = workspace;          // (16, wp)
  float* w_copy = values_tp + d * wp;    // (rp, wp), where the weights come contiguous
  float* ds_all = w_copy + rp * wp;      // (rp, wp)
  // Padded rows are read where they are: copying the kept weights, out of cache after a decoding
  // step, into padded rows was a tenth of this function's time at N = 50.
  const bool in_place = weights_stride == wp;
  float* outer = ds_all + rp * wp;       // (16, wp)
  float* partial_c = outer + d * wp;     // (rp, 16)
  for (int64_t h = 0; h < heads; ++h) {
    const float* kh = keys + h * width * d;
    const float* vt = values_t + h * d * width;
    const float* wh = weights + h * rows * weights_stride;
    const float* qh = q + h * q_head_stride;
    const float* gh = grad_out + h * d;  // row p at gh + p * heads * d
    // The operands come in the layouts the products read (node by node for the keys, coordinate
    // by coordinate for the values), laid out once per rollout by the caller: a transposition
    // here, at every decoding step, was a sixth of this function's time at N = 50.
    for (int64_t k = 0; k < d; ++k) copy_padded_row(vt + k * width, width, wp, values_tp + k * wp);
    const float* w_all = in_place ? wh : w_copy;  // rows `wp` apart, zero beyond the width
    if (!in_place) {
      for (int64_t p = 0; p < rows; ++p) copy_padded_row(wh + p * weights_stride, width, wp, w_copy + p * wp);
    }
    // dW, kDwRows rows at a time, into dS's rows, and each row's 16 partial sums of w dW
    // (0 at every padding: w is 0 there). A last odd row is computed twice (its gradient row read
    // for both) and stored once.
    for (int64_t p0 = 0; p0 < rows; p0 += kDwRows) {
      const float* g[kDwRows];
      const float* w[kDwRows];
      #pragma GCC unroll 4
      for (int r = 0; r < kDwRows; ++r) {
        const int64_t p = p0 + r < rows ? p0 + r : rows - 1;
        g[r] = gh + p * heads * d;
        w[r] = w_all + p * wp;
      }
      Vec16 c_lanes[kDwRows] = {};
      for (int64_t b0 = 0; b0 < blocks; b0 += kDwBlocks) {
        Vec16 acc[kDwRows][kDwBlocks] = {};
        const int64_t nb = blocks - b0 < kDwBlocks ? blocks - b0 : kDwBlocks;
        #pragma GCC unroll 16
        for (int64_t k = 0; k < d; ++k) {
          Vec16 gk[kDwRows];
          #pragma GCC unroll 4
          for (int r = 0; r < kDwRows; ++r) gk[r] = splat16(g[r][k]);
          const float* row = values_tp + k * wp + b0 * d;
          #pragma GCC unroll 16
          for (int t = 0; t < kDwBlocks; ++t) {
            if (t >= nb) continue;
            const Vec16 x = load16(row + t * d);
            #pragma GCC unroll 4
            for (int r = 0; r < kDwRows; ++r) acc[r][t] += gk[r] * x;
          }
        }
        #pragma GCC unroll 16
        for (int t = 0; t < kDwBlocks; ++t) {
          if (t >= nb) continue;
          #pragma GCC unroll 4
          for (int r = 0; r < kDwRows; ++r) {
            if (p0 + r < rows) store16(ds_all + (p0 + r) * wp + (b0 + t) * d, acc[r][t]);
            c_lanes[r] += load16(w[r] + (b0 + t) * d) * acc[r][t];
          }
        }
      }
      for (int r = 0; r < kDwRows && p0 + r < rows; ++r) store16(partial_c + (p0 + r) * d, c_lanes[r]);
    }
    // c[p]: each row's 16 partial sums added lane by lane in lane order, kCRows rows side by side
    // (one row's sum is a chain of 16 dependent additions; interleaved, the rows' chains overlap).
    for (int64_t p0 = 0; p0 < rows; p0 += kCRows) {
      float c[kCRows] = {};
      #pragma GCC unroll 16
      for (int64_t l = 0; l < d; ++l) {
        #pragma GCC unroll 16
        for (int r = 0; r < kCRows; ++r) c[r] += partial_c[(p0 + r) * d + l];
      }
      for (int r = 0; r < kCRows && p0 + r < rows; ++r) {
        float* ds = ds_all + (p0 + r) * wp;
        const float* w = w_all + (p0 + r) * wp;
        const Vec16 cv = splat16(c[r]), quarter = splat16(0.25f);
        for (int64_t b = 0; b < blocks; ++b) store16(ds + b * d, load16(w + b * d) * (load16(ds + b * d) - cv) * quarter);
      }
    }
    for (int64_t p = rows; p < rp; ++p) {
      for (int64_t j = 0; j < wp; ++j) ds_all[p * wp + j] = 0.0f;
    }
    // dq, kDqRows rows at a time: each node's key loaded once for them all.
    for (int64_t p0 = 0; p0 < rp; p0 += kDqRows) {
      Vec16 dq[kDqRows] = {};
      for (int64_t j = 0; j < width; ++j) {
        const Vec16 key = load16(kh + j * d);
        #pragma GCC unroll 16
        for (int r = 0; r < kDqRows; ++r) dq[r] += splat16(ds_all[(p0 + r) * wp + j]) * key;
      }
      for (int r = 0; r < kDqRows && p0 + r < rows; ++r) store16(grad_q + ((p0 + r) * heads + h) * d, dq[r]);
    }
    // dkeys^T = q^T dS, straight into keys_t's layout.
    outer_product_rows(qh, q_row_stride, ds_all, rows, wp, outer);
    float* gk = grad_keys_t + h * d * width;
    for (int64_t k = 0; k < d; ++k) {
      for (int64_t j = 0; j < width; ++j) gk[k * width + j] = outer[k * wp + j];
    }
    // dvalues^T = g^T W, straight into values_t's layout.
    outer_product_rows(gh, heads * d, w_all, rows, wp, outer);
    float* gv = grad_values_t + h * d * width;
    for (int64_t k = 0; k < d; ++k) {
      for (int64_t j = 0; j < width; ++j) gv[k * width + j] = outer[k * wp + j];
    }
  }
}
