#include "models/fast_encoder.h"

#include <ATen/ATen.h>
#include <ATen/record_function.h>

#include <vector>

#include "models/blocks.h"

namespace nco::model {

at::Tensor fast_multi_head_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                                     const kernels::FastAttentionKernels* with) {
  const kernels::FastAttentionKernels* kernel = with != nullptr ? with : kernels::active_fast_attention();
  constexpr int64_t kHeadWidth = 16;
  if (kernel == nullptr || q.dim() != 4 || k.dim() != 4 || v.dim() != 4) return {};
  const int64_t b = q.size(0), h = q.size(1), n = q.size(2), d = q.size(3), m = k.size(2);
  const bool shapes = d == kHeadWidth && k.size(0) == b && k.size(1) == h && k.size(3) == d && v.sizes() == k.sizes() &&
                      n > 0 && m > 0;
  const bool types = q.scalar_type() == at::kFloat && k.scalar_type() == at::kFloat && v.scalar_type() == at::kFloat;
  if (!shapes || !types || q.stride(3) != 1) return {};
  RECORD_FUNCTION("nco::fast_self_attention", std::vector<c10::IValue>({q, k, v}));
  // The kernel's layouts: keys transposed (B, H, 16, M) and values (B, H, M, 16), contiguous (a
  // copy of 2 M d floats per instance, against the 4 N M d multiply-adds of the products).
  const auto keys_t = k.transpose(2, 3).contiguous();
  const auto values = v.contiguous();
  auto out = at::empty({b, n, h * d}, q.options());
  // No mask: one row of zeros per query, shared by every instance.
  thread_local std::vector<float> zeros, workspace;
  zeros.assign(static_cast<std::size_t>(n * m), 0.0f);
  workspace.resize(static_cast<std::size_t>(kernel->glimpse_workspace(m)));
  const float* q_data = q.data_ptr<float>();
  const float* keys_data = keys_t.data_ptr<float>();
  const float* values_data = values.data_ptr<float>();
  float* out_data = out.data_ptr<float>();
  for (int64_t i = 0; i < b; ++i) {
    kernel->glimpse(q_data + i * q.stride(0), q.stride(1), q.stride(2), keys_data + i * keys_t.stride(0),
                    values_data + i * values.stride(0), zeros.data(), h, n, m, workspace.data(), out_data + i * out.stride(0),
                    nullptr);
  }
  return out;
}

at::Tensor self_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v, DecoderArithmetic arithmetic) {
  const bool tracked = at::GradMode::is_enabled() && (q.requires_grad() || k.requires_grad() || v.requires_grad());
  if (arithmetic == DecoderArithmetic::Fast && !tracked) {
    auto out = fast_multi_head_attention(q, k, v);
    if (out.defined()) return out;
  }
  return multi_head_attention(q, k, v);
}

void set_attention_arithmetic(torch::nn::Module& model, DecoderArithmetic arithmetic) {
  if (auto* self = dynamic_cast<AttentionArithmetic*>(&model)) self->set_attention_arithmetic(arithmetic);
  for (const auto& module : model.modules(/*include_self=*/false)) {
    if (auto* layer = dynamic_cast<AttentionArithmetic*>(module.get())) layer->set_attention_arithmetic(arithmetic);
  }
}

}  // namespace nco::model
