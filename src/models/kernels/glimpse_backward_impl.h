// The glimpse's backward pass for one instance (fast_attention.h, glimpse_backward), written once
// in plain loops over the 16 floats of a head and over the nodes, and compiled by each kernel unit
// for its own instruction set (the compiler vectorises the loops at that unit's width). Included
// only by those units, inside their anonymous namespace: every function here has internal linkage,
// so no unit's copy can stand in for another's (tests/lint/kernel_unit_symbols.sh); nothing from
// the standard library is instantiated either.
//
// Given the forward's attention weights w (rows x width per head) and the output's gradient g,
// per head and query row p (scale 1/4 = 1/sqrt(16), exact):
//   dW[p, j]  = g[p] . values[j]
//   c[p]      = sum_j w[p, j] dW[p, j]
//   dS[p, j]  = w[p, j] (dW[p, j] - c[p]) / 4         (the softmax's backward, then the scale)
//   dq[p]     = sum_j dS[p, j] keys[j]
//   dkeys[j] += dS[p, j] q[p],   dvalues[j] += w[p, j] g[p]
// The official path computes the same sums as four batched products and torch's softmax
// backward; here a row's terms are formed and consumed while they are in registers and L1, and
// the node loops run at the full vector width. Other summation orders: other bits, the same
// function to float round-off.
// (No includes: it is included inside a namespace; int64_t comes with fast_attention.h.)
#pragma once

#if !defined(NCO_KERNEL_UNIT)
#error "glimpse_backward_impl.h belongs to the kernel units compiled for one instruction set"
#endif

constexpr int64_t kBackwardHead = 16;

// Floats of workspace glimpse_backward needs: the keys node by node (width x 16), the values
// transposed (16 x width), and one row of dW and dS.
int64_t glimpse_backward_workspace(int64_t width) { return 2 * kBackwardHead * width + 2 * width; }

void glimpse_backward(const float* q, int64_t q_head_stride, int64_t q_row_stride, const float* keys_t, const float* values,
                      const float* weights, const float* grad_out, int64_t heads, int64_t rows, int64_t width, float* workspace,
                      float* grad_q, float* grad_keys_t, float* grad_values) {
  constexpr int64_t d = kBackwardHead;
  float* keys = workspace;                // (width, 16): node j's key at keys + j * 16
  float* values_t = keys + d * width;     // (16, width)
  float* dw = values_t + d * width;       // (width)
  float* ds = dw + width;                 // (width)
  for (int64_t h = 0; h < heads; ++h) {
    const float* kt = keys_t + h * d * width;
    const float* v = values + h * width * d;
    float* gk = grad_keys_t + h * d * width;
    float* gv = grad_values + h * width * d;
    for (int64_t j = 0; j < width; ++j) {
      for (int64_t k = 0; k < d; ++k) {
        keys[j * d + k] = kt[k * width + j];
        values_t[k * width + j] = v[j * d + k];
      }
    }
    for (int64_t i = 0; i < d * width; ++i) gk[i] = 0.0f;
    for (int64_t i = 0; i < width * d; ++i) gv[i] = 0.0f;
    for (int64_t p = 0; p < rows; ++p) {
      const float* qp = q + h * q_head_stride + p * q_row_stride;
      const float* g = grad_out + p * heads * d + h * d;
      const float* w = weights + (h * rows + p) * width;
      // dW over the nodes, one head coordinate at a time (each dW[j] summed in k's order).
      for (int64_t j = 0; j < width; ++j) dw[j] = 0.0f;
      for (int64_t k = 0; k < d; ++k) {
        const float gk_scalar = g[k];
        const float* vt = values_t + k * width;
        for (int64_t j = 0; j < width; ++j) dw[j] += gk_scalar * vt[j];
      }
      // c in 16 partial sums (vectorised without reassociating any one of them).
      float partial[kBackwardHead] = {};
      int64_t j0 = 0;
      for (; j0 + d <= width; j0 += d) {
        for (int64_t l = 0; l < d; ++l) partial[l] += w[j0 + l] * dw[j0 + l];
      }
      for (int64_t l = 0; j0 + l < width; ++l) partial[l] += w[j0 + l] * dw[j0 + l];
      float c = 0.0f;
      for (int64_t l = 0; l < d; ++l) c += partial[l];
      for (int64_t j = 0; j < width; ++j) ds[j] = w[j] * (dw[j] - c) * 0.25f;
      // dq: the nodes' keys weighted by dS, 16 accumulators.
      float dq[kBackwardHead] = {};
      for (int64_t j = 0; j < width; ++j) {
        const float s = ds[j];
        for (int64_t k = 0; k < d; ++k) dq[k] += s * keys[j * d + k];
      }
      float* out_q = grad_q + (h * rows + p) * d;
      for (int64_t k = 0; k < d; ++k) out_q[k] = dq[k];
      // dkeys (in keys_t's layout: coordinate by coordinate over the nodes) and dvalues.
      for (int64_t k = 0; k < d; ++k) {
        const float qk = qp[k];
        float* row = gk + k * width;
        for (int64_t j = 0; j < width; ++j) row[j] += ds[j] * qk;
      }
      for (int64_t j = 0; j < width; ++j) {
        const float wj = w[j];
        for (int64_t k = 0; k < d; ++k) gv[j * d + k] += wj * g[k];
      }
    }
  }
}
