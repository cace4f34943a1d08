#include "models/fast_encoder.h"

#include <ATen/ATen.h>

#include "models/blocks.h"
#include "models/fast_decoder.h"

namespace nco::model {

at::Tensor fast_multi_head_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                                     const kernels::FastAttentionKernels* with) {
  constexpr int64_t kHeadWidth = 16;
  const kernels::FastAttentionKernels* kernel = with != nullptr ? with : kernels::active_fast_attention();
  // Before the copies below: whether the glimpse kernel can take these at all (it checks the rest).
  if (kernel == nullptr || q.dim() != 4 || k.dim() != 4 || v.dim() != 4 || q.size(3) != kHeadWidth || k.size(3) != kHeadWidth) {
    return {};
  }
  // The kernel's layouts: keys transposed (B, H, 16, M) and values (B, H, M, 16), contiguous (a
  // copy of 2 M d floats per instance, against the 4 N M d multiply-adds of the products), and no
  // mask: one (N, M) row block of zeros shared by every instance.
  const auto mask = at::zeros({1, q.size(2), k.size(2)}, q.options()).expand({q.size(0), q.size(2), k.size(2)});
  return fast_glimpse(q, k.transpose(2, 3).contiguous(), v.contiguous(), mask, kernel);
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
