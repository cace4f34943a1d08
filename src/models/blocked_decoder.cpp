#include "models/blocked_decoder.h"

#include <ATen/ATen.h>
#include <ATen/record_function.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "models/batched_gemm.h"
#include "models/kernels/masked_softmax.h"

namespace nco::model {

namespace {

// 16 Ki floats (64 KiB): a block's scores beside the head's keys and values (16 x M floats each at
// d = 16) stay in a core's L2 cache; at M > 341 the 48-row minimum takes over (192 KiB at M = 1001).
constexpr int64_t default_block_floats = 16384;
// Blocks start at multiples of this many rows: see the header.
constexpr int64_t row_granule = 48;

}  // namespace

int64_t decoder_block_rows(int64_t rows, int64_t width, int64_t block_floats) {
  const int64_t fitting = block_floats / std::max<int64_t>(1, width) / row_granule * row_granule;
  return std::min(rows, std::max(row_granule, fitting));
}

at::Tensor blocked_glimpse(const at::Tensor& q, const at::Tensor& keys_t, const at::Tensor& values, const at::Tensor& mask,
                           int64_t block_floats) {
  if (!kernels::masked_softmax_supported() || q.dim() != 4 || keys_t.dim() != 4 || values.dim() != 4 || mask.dim() != 3) {
    return {};
  }
  const int64_t b = q.size(0), h = q.size(1), p = q.size(2), d = q.size(3), m = keys_t.size(3);
  const bool types = q.scalar_type() == at::kFloat && keys_t.scalar_type() == at::kFloat &&
                     values.scalar_type() == at::kFloat && mask.scalar_type() == at::kFloat;
  const bool shapes = keys_t.size(0) == b && keys_t.size(1) == h && keys_t.size(2) == d && values.size(0) == b &&
                      values.size(1) == h && values.size(2) == m && values.size(3) == d && mask.size(0) == b &&
                      mask.size(1) == p && mask.size(2) == m;
  const bool layouts = q.stride(3) == 1 && keys_t.is_contiguous() && values.is_contiguous() && mask.is_contiguous();
  // Both of the unblocked path's products must be BLAS's, or the bits would be ATen's loops'.
  if (!types || !shapes || !layouts || !product_goes_to_blas(p, d, m) || !product_goes_to_blas(p, m, d)) return {};
  RECORD_FUNCTION("nco::blocked_glimpse", std::vector<c10::IValue>({q, keys_t, values}));

  const int64_t block = decoder_block_rows(p, m, block_floats > 0 ? block_floats : default_block_floats);
  // Heads concatenated, as the unblocked path's transpose and reshape leave them.
  auto out = at::empty({b, p, h * d}, q.options());
  std::vector<float> scores(static_cast<std::size_t>(block * m));
  const float scale = std::sqrt(static_cast<float>(d));  // correctly rounded: torch's sqrt of the tensor d
  const float* q_data = q.data_ptr<float>();
  const float* k_data = keys_t.data_ptr<float>();
  const float* v_data = values.data_ptr<float>();
  const float* mask_data = mask.data_ptr<float>();
  float* out_data = out.data_ptr<float>();
  const int64_t q_row = q.stride(2);
  for (int64_t i = 0; i < b; ++i) {
    for (int64_t j = 0; j < h; ++j) {
      const float* q_head = q_data + i * q.stride(0) + j * q.stride(1);
      const float* k_head = k_data + (i * h + j) * d * m;
      const float* v_head = v_data + (i * h + j) * m * d;
      for (int64_t row = 0; row < p; row += block) {
        const int64_t rows = std::min(block, p - row);
        if (!row_major_sgemm(rows, d, m, q_head + row * q_row, q_row, k_head, m, scores.data(), m)) return {};
        kernels::masked_softmax(scores.data(), mask_data + (i * p + row) * m, 1, 1, rows, m, scale);
        row_major_sgemm(rows, m, d, scores.data(), m, v_head, d, out_data + (i * p + row) * h * d + j * d, h * d);
      }
    }
  }
  return out;
}

FusedPointer fused_pointer_saving(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& node_bias,
                                  const at::Tensor& mask, double clip, bool keep_tanh) {
  if (!kernels::masked_softmax_supported() || state.dim() != 3 || keys.dim() != 3 || mask.dim() != 3) return {};
  const int64_t b = state.size(0), p = state.size(1), d = state.size(2), m = keys.size(2);
  const bool types = state.scalar_type() == at::kFloat && keys.scalar_type() == at::kFloat && mask.scalar_type() == at::kFloat;
  // keys: contiguous, or the transpose of a contiguous (B, M, d), which BLAS reads as a
  // transposed operand (as batched_matmul_any hands it over).
  const bool keys_rows = keys.is_contiguous();
  const bool keys_transposed = keys.stride(1) == 1 && keys.stride(2) == d && keys.stride(0) == m * d;
  const bool layouts = state.is_contiguous() && keys.size(0) == b && keys.size(1) == d && (keys_rows || keys_transposed) &&
                       mask.is_contiguous() && mask.size(0) == b && mask.size(1) == p && mask.size(2) == m;
  const bool bias_ok = !node_bias.defined() || (node_bias.scalar_type() == at::kFloat && node_bias.is_contiguous() &&
                                                node_bias.dim() == 3 && node_bias.size(0) == b && node_bias.size(1) == 1 &&
                                                node_bias.size(2) == m);
  if (!types || !layouts || !bias_ok || !product_goes_to_blas(p, d, m)) return {};
  RECORD_FUNCTION("nco::fused_pointer", std::vector<c10::IValue>({state, keys}));

  FusedPointer out;
  out.probs = at::empty({b, p, m}, state.options());
  if (keep_tanh) out.tanh = at::empty({b, p, m}, state.options());
  // The unblocked path divides by the double sqrt(d), which torch rounds to float for a float tensor.
  const float scale = static_cast<float>(std::sqrt(static_cast<double>(d)));
  const float clip_f = static_cast<float>(clip);
  const float* state_data = state.data_ptr<float>();
  const float* keys_data = keys.data_ptr<float>();
  float* out_data = out.probs.data_ptr<float>();
  const int64_t keys_ld = keys_rows ? m : d;
  const OperandB keys_layout = keys_rows ? OperandB::Rows : OperandB::TransposedRows;
  for (int64_t i = 0; i < b; ++i) {
    // The whole instance at once: with d = 128 BLAS packs the keys once per call, and that costs
    // more, per block of rows, than reading the scores back from memory (measured).
    if (!row_major_sgemm(p, d, m, state_data + i * p * d, d, keys_data + i * d * m, keys_ld, out_data + i * p * m, m,
                         keys_layout)) {
      return {};
    }
  }
  kernels::pointer_softmax_saving(out_data, keep_tanh ? out.tanh.data_ptr<float>() : nullptr, mask.data_ptr<float>(),
                                  node_bias.defined() ? node_bias.data_ptr<float>() : nullptr, b, p, m, scale, clip_f);
  return out;
}

at::Tensor fused_pointer(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& mask, double clip) {
  return fused_pointer_saving(state, keys, at::Tensor(), mask, clip, false).probs;
}

at::Tensor fused_pointer_score_gradient(const at::Tensor& tanh, const at::Tensor& kept, const at::Tensor& grad, double clip,
                                        int64_t d, bool contracted_sum) {
  if (!kernels::masked_softmax_supported() || tanh.dim() != 3) return {};
  const bool boolean = kept.scalar_type() == at::kBool;
  const bool types = tanh.scalar_type() == at::kFloat && grad.scalar_type() == at::kFloat &&
                     (boolean || kept.scalar_type() == at::kFloat);
  if (!types || !tanh.is_contiguous() || !grad.is_contiguous() || !kept.is_contiguous() || grad.sizes() != tanh.sizes() ||
      kept.sizes() != tanh.sizes()) {
    return {};
  }
  RECORD_FUNCTION("nco::fused_pointer_backward", std::vector<c10::IValue>({tanh, grad}));
  const int64_t m = tanh.size(2), rows = tanh.numel() / std::max<int64_t>(1, m);
  auto out = at::empty_like(tanh);
  std::vector<float> scratch(static_cast<std::size_t>(m));
  static_assert(sizeof(bool) == sizeof(uint8_t), "a bool tensor's bytes are read as uint8_t");
  kernels::pointer_softmax_backward(tanh.data_ptr<float>(), boolean ? reinterpret_cast<const uint8_t*>(kept.data_ptr<bool>()) : nullptr,
                                    boolean ? nullptr : kept.data_ptr<float>(), grad.data_ptr<float>(), out.data_ptr<float>(),
                                    scratch.data(), rows, m, static_cast<float>(std::sqrt(static_cast<double>(d))),
                                    static_cast<float>(clip), contracted_sum);
  return out;
}

}  // namespace nco::model
