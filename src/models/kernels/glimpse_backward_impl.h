// The glimpse's backward pass for one instance (fast_attention.h, glimpse_backward), written with
// GCC's 16-float vector type (one head of d = 16: one AVX-512 register) and compiled by the
// AVX-512 unit. (GCC lowers the 16-float vectors poorly to AVX2, where each is two registers:
// measured 12x slower than at AVX-512 even with AVX2-sized tiles, 5x slower than the official
// backward, so the AVX2 unit has none and runs the official backward.) Included inside the unit's anonymous namespace: every function
// here has internal linkage (tests/lint/kernel_unit_symbols.sh); nothing from the standard
// library is instantiated either.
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

typedef float Vec16 __attribute__((vector_size(64)));

constexpr int64_t kBackwardHead = 16;
// Register tiles (AVX-512 has 32 registers; the tile loops are unrolled so that the accumulators
// stay in registers, which -O2 alone does not do): the outer products dkeys^T = q^T dS and dvalues^T =
// g^T W accumulate 8 coordinates x 2 registers of 16 nodes (16 accumulators; 2 vector loads and 8
// broadcasts per 16 FMAs), dq 4 rows at a time (one load of a node's key per 4 FMAs), dW 4
// registers at a time (independent chains of FMAs over the 16 coordinates).
constexpr int kTileCoordinates = 8;
constexpr int kTileBlocks = 2;
constexpr int kDqRows = 4;
constexpr int kDwBlocks = 4;

inline Vec16 load16(const float* p) {
  Vec16 v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
inline void store16(float* p, Vec16 v) { __builtin_memcpy(p, &v, sizeof v); }
inline Vec16 splat16(float x) { return Vec16{} + x; }
// Nodes padded to whole tiles of kTileBlocks registers; rows to whole groups of kDqRows.
inline int64_t padded_width(int64_t n) {
  const int64_t tile = kTileBlocks * kBackwardHead;
  return (n + tile - 1) / tile * tile;
}
inline int64_t padded_rows(int64_t n) { return (n + kDqRows - 1) / kDqRows * kDqRows; }

// Floats of workspace: the keys node by node (width x 16); padded, the values transposed (16 x W),
// the weights and dS of every row (R x W each), one outer product (16 x W) and one row of dW (W).
int64_t glimpse_backward_workspace(int64_t rows, int64_t width) {
  const int64_t w = padded_width(width), r = padded_rows(rows);
  return kBackwardHead * width + kBackwardHead * w + 2 * r * w + kBackwardHead * w + w;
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

void glimpse_backward(const float* q, int64_t q_head_stride, int64_t q_row_stride, const float* keys_t, const float* values,
                      const float* weights, const float* grad_out, int64_t heads, int64_t rows, int64_t width, float* workspace,
                      float* grad_q, float* grad_keys_t, float* grad_values) {
  constexpr int64_t d = kBackwardHead;
  const int64_t wp = padded_width(width), blocks = wp / d, rp = padded_rows(rows);
  float* keys = workspace;               // (width, 16)
  float* values_t = keys + d * width;    // (16, wp)
  float* w_all = values_t + d * wp;      // (rp, wp)
  float* ds_all = w_all + rp * wp;       // (rp, wp)
  float* outer = ds_all + rp * wp;       // (16, wp)
  float* dw = outer + d * wp;            // (wp)
  for (int64_t h = 0; h < heads; ++h) {
    const float* kt = keys_t + h * d * width;
    const float* v = values + h * width * d;
    const float* wh = weights + h * rows * width;
    const float* qh = q + h * q_head_stride;
    const float* gh = grad_out + h * d;  // row p at gh + p * heads * d
    for (int64_t j = 0; j < width; ++j) {
      for (int64_t k = 0; k < d; ++k) {
        keys[j * d + k] = kt[k * width + j];
        values_t[k * wp + j] = v[j * d + k];
      }
    }
    for (int64_t k = 0; k < d; ++k) {
      for (int64_t j = width; j < wp; ++j) values_t[k * wp + j] = 0.0f;
    }
    // Whole rows copied, then only the padding zeroed: a select per element here was a third of
    // this function's time in an MTPOMO N = 50 training step (perf samples 3861 -> 2484, the
    // whole step's about 2 % fewer).
    for (int64_t p = 0; p < rows; ++p) {
      __builtin_memcpy(w_all + p * wp, wh + p * width, static_cast<unsigned long>(width) * sizeof(float));
      for (int64_t j = width; j < wp; ++j) w_all[p * wp + j] = 0.0f;
    }
    for (int64_t p = rows; p < rp; ++p) {
      for (int64_t j = 0; j < wp; ++j) w_all[p * wp + j] = 0.0f;
    }
    // Row by row: dW, c, dS (0 at every padding: w is 0 there).
    for (int64_t p = 0; p < rows; ++p) {
      const float* g = gh + p * heads * d;
      const float* w = w_all + p * wp;
      Vec16 c_lanes{};
      for (int64_t b0 = 0; b0 < blocks; b0 += kDwBlocks) {
        Vec16 acc[kDwBlocks] = {};
        const int64_t nb = blocks - b0 < kDwBlocks ? blocks - b0 : kDwBlocks;
        #pragma GCC unroll 16
        for (int64_t k = 0; k < d; ++k) {
          const Vec16 gk = splat16(g[k]);
          const float* row = values_t + k * wp + b0 * d;
          #pragma GCC unroll 16
          for (int t = 0; t < kDwBlocks; ++t) {
            if (t < nb) acc[t] += gk * load16(row + t * d);
          }
        }
        #pragma GCC unroll 16
        for (int t = 0; t < kDwBlocks; ++t) {
          if (t >= nb) continue;
          store16(dw + (b0 + t) * d, acc[t]);
          c_lanes += load16(w + (b0 + t) * d) * acc[t];
        }
      }
      float c = 0.0f;
      for (int64_t l = 0; l < d; ++l) c += c_lanes[l];
      float* ds = ds_all + p * wp;
      const Vec16 cv = splat16(c), quarter = splat16(0.25f);
      for (int64_t b = 0; b < blocks; ++b) store16(ds + b * d, load16(w + b * d) * (load16(dw + b * d) - cv) * quarter);
    }
    for (int64_t p = rows; p < rp; ++p) {
      for (int64_t j = 0; j < wp; ++j) ds_all[p * wp + j] = 0.0f;
    }
    // dq, kDqRows rows at a time: each node's key loaded once for them all.
    for (int64_t p0 = 0; p0 < rp; p0 += kDqRows) {
      Vec16 dq[kDqRows] = {};
      for (int64_t j = 0; j < width; ++j) {
        const Vec16 key = load16(keys + j * d);
        #pragma GCC unroll 16
        for (int r = 0; r < kDqRows; ++r) dq[r] += splat16(ds_all[(p0 + r) * wp + j]) * key;
      }
      for (int r = 0; r < kDqRows && p0 + r < rows; ++r) store16(grad_q + (h * rows + p0 + r) * d, dq[r]);
    }
    // dkeys^T = q^T dS, straight into keys_t's layout.
    outer_product_rows(qh, q_row_stride, ds_all, rows, wp, outer);
    float* gk = grad_keys_t + h * d * width;
    for (int64_t k = 0; k < d; ++k) {
      for (int64_t j = 0; j < width; ++j) gk[k * width + j] = outer[k * wp + j];
    }
    // dvalues^T = g^T W, then transposed into values' layout.
    outer_product_rows(gh, heads * d, w_all, rows, wp, outer);
    float* gv = grad_values + h * width * d;
    for (int64_t j = 0; j < width; ++j) {
      for (int64_t k = 0; k < d; ++k) gv[j * d + k] = outer[k * wp + j];
    }
  }
}
