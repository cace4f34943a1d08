// The glimpse's backward pass for one instance (fast_attention.h, glimpse_backward), written with
// GCC's 16-float vector type (one head of d = 16: one AVX-512 register) and compiled by the
// AVX-512 unit. (Lowered to AVX2, where a 16-float vector is two registers, its accumulator
// blocks spill: measured 8x slower than the official backward, so the AVX2 unit has none and
// runs the official backward.) Included inside the unit's anonymous namespace: every function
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
// backward. Here a head's operands sit in the workspace padded to whole registers of 16 nodes,
// and every sum accumulates in registers: dW 16 nodes at a time over the 16 coordinates, dS and
// dq row by row, dkeys a block of 16 nodes by several coordinates at a time over the rows, dvalues
// several nodes at a time over the rows. Other summation orders: other bits, the same function to
// float round-off.
// (No includes: it is included inside a namespace; int64_t comes with fast_attention.h.)
#pragma once

#if !defined(NCO_KERNEL_UNIT)
#error "glimpse_backward_impl.h belongs to the kernel units compiled for one instruction set"
#endif

typedef float Vec16 __attribute__((vector_size(64)));

constexpr int64_t kBackwardHead = 16;
// Accumulators per pass: 16-float registers of dkeys (coordinates) and of dvalues (nodes); within
// AVX-512's 32 registers, or AVX2's 16 (where each is two).
// AVX-512's 32 registers; dW and dq in several chains, so that an FMA's latency (4 cycles) does
// not serialise them.
constexpr int kKeyCoordinates = 16;
constexpr int kValueNodes = 8;
constexpr int kDwBlocks = 4;
constexpr int kDqChains = 4;

inline Vec16 load16(const float* p) {
  Vec16 v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
inline void store16(float* p, Vec16 v) { __builtin_memcpy(p, &v, sizeof v); }
inline Vec16 splat16(float x) { return Vec16{} + x; }
inline int64_t padded16(int64_t n) { return (n + kBackwardHead - 1) / kBackwardHead * kBackwardHead; }

// Floats of workspace: the keys node by node (width x 16), and padded to whole registers the
// values transposed (16 x W), the weights and dS of every row (rows x W each), dkeys (16 x W) and
// one row of dW (W), W = width rounded up to 16.
int64_t glimpse_backward_workspace(int64_t rows, int64_t width) {
  const int64_t w = padded16(width);
  return kBackwardHead * width + kBackwardHead * w + 2 * rows * w + kBackwardHead * w + w;
}

void glimpse_backward(const float* q, int64_t q_head_stride, int64_t q_row_stride, const float* keys_t, const float* values,
                      const float* weights, const float* grad_out, int64_t heads, int64_t rows, int64_t width, float* workspace,
                      float* grad_q, float* grad_keys_t, float* grad_values) {
  constexpr int64_t d = kBackwardHead;
  const int64_t wp = padded16(width), blocks = wp / d;
  float* keys = workspace;               // (width, 16)
  float* values_t = keys + d * width;    // (16, wp)
  float* w_all = values_t + d * wp;      // (rows, wp)
  float* ds_all = w_all + rows * wp;     // (rows, wp)
  float* dk = ds_all + rows * wp;        // (16, wp)
  float* dw = dk + d * wp;               // (wp)
  for (int64_t h = 0; h < heads; ++h) {
    const float* kt = keys_t + h * d * width;
    const float* v = values + h * width * d;
    const float* wh = weights + h * rows * width;
    for (int64_t j = 0; j < width; ++j) {
      for (int64_t k = 0; k < d; ++k) {
        keys[j * d + k] = kt[k * width + j];
        values_t[k * wp + j] = v[j * d + k];
      }
    }
    for (int64_t k = 0; k < d; ++k) {
      for (int64_t j = width; j < wp; ++j) values_t[k * wp + j] = 0.0f;
    }
    for (int64_t p = 0; p < rows; ++p) {
      for (int64_t j = 0; j < width; ++j) w_all[p * wp + j] = wh[p * width + j];
      for (int64_t j = width; j < wp; ++j) w_all[p * wp + j] = 0.0f;
    }
    // Row by row: dW a register of 16 nodes at a time, c, dS (0 at the padding: w is 0 there), dq.
    for (int64_t p = 0; p < rows; ++p) {
      const float* g = grad_out + p * heads * d + h * d;
      const float* w = w_all + p * wp;
      // Up to kDwBlocks registers of dW at once: independent chains of FMAs over k.
      Vec16 c_lanes{};
      for (int64_t b0 = 0; b0 < blocks; b0 += kDwBlocks) {
        Vec16 acc[kDwBlocks] = {};
        const int64_t nb = blocks - b0 < kDwBlocks ? blocks - b0 : kDwBlocks;
        for (int64_t k = 0; k < d; ++k) {
          const Vec16 gk = splat16(g[k]);
          const float* row = values_t + k * wp + b0 * d;
          for (int t = 0; t < kDwBlocks; ++t) {
            if (t < nb) acc[t] += gk * load16(row + t * d);
          }
        }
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
      // dq in kDqChains independent chains over the nodes, added at the end.
      Vec16 dq[kDqChains] = {};
      int64_t j = 0;
      for (; j + kDqChains <= width; j += kDqChains) {
        for (int t = 0; t < kDqChains; ++t) dq[t] += splat16(ds[j + t]) * load16(keys + (j + t) * d);
      }
      for (int t = 0; j < width; ++j, ++t) dq[t] += splat16(ds[j]) * load16(keys + j * d);
      Vec16 sum = dq[0];
      for (int t = 1; t < kDqChains; ++t) sum += dq[t];
      store16(grad_q + (h * rows + p) * d, sum);
    }
    // dkeys (keys_t's layout, padded): a block of 16 nodes by kKeyCoordinates coordinates, over the rows.
    for (int64_t b = 0; b < blocks; ++b) {
      for (int64_t k0 = 0; k0 < d; k0 += kKeyCoordinates) {
        Vec16 acc[kKeyCoordinates] = {};
        for (int64_t p = 0; p < rows; ++p) {
          const Vec16 s = load16(ds_all + p * wp + b * d);
          const float* qp = q + h * q_head_stride + p * q_row_stride + k0;
          for (int t = 0; t < kKeyCoordinates; ++t) acc[t] += splat16(qp[t]) * s;
        }
        for (int t = 0; t < kKeyCoordinates; ++t) store16(dk + (k0 + t) * wp + b * d, acc[t]);
      }
    }
    float* gk = grad_keys_t + h * d * width;
    for (int64_t k = 0; k < d; ++k) {
      for (int64_t j = 0; j < width; ++j) gk[k * width + j] = dk[k * wp + j];
    }
    // dvalues: kValueNodes nodes at a time (the padding's weights are 0), over the rows.
    float* gv = grad_values + h * width * d;
    for (int64_t j0 = 0; j0 < width; j0 += kValueNodes) {
      Vec16 acc[kValueNodes] = {};
      for (int64_t p = 0; p < rows; ++p) {
        const Vec16 g = load16(grad_out + p * heads * d + h * d);
        const float* w = w_all + p * wp + j0;  // j0 + kValueNodes <= wp: within the padded row
        for (int t = 0; t < kValueNodes; ++t) acc[t] += splat16(w[t]) * g;
      }
      for (int t = 0; t < kValueNodes && j0 + t < width; ++t) store16(gv + (j0 + t) * d, acc[t]);
    }
  }
}
