#include "models/fast_encoder.h"

#include <ATen/ATen.h>

#include "models/blocks.h"
#include "models/fast_decoder.h"
#include "models/glimpse.h"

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

namespace {

// Under autograd: the decoder's recomputing glimpse with every node visible (an all-true mask,
// one (N, M) block shared by every instance), whose Fast path is the fused forward (writing out
// the weights where the step keeps them) and the fused backward. Only where both kernels run
// (fast_attention_available) and heads are 16 wide; elsewhere undefined (the official path).
at::Tensor fused_attention_under_autograd(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v) {
  constexpr int64_t kHeadWidth = 16;
  if (!fast_attention_available() || q.dim() != 4 || k.dim() != 4 || v.dim() != 4 || q.size(3) != kHeadWidth ||
      k.size(3) != kHeadWidth || v.size(3) != kHeadWidth || q.scalar_type() != at::kFloat) {
    return {};
  }
  const int64_t b = q.size(0), n = q.size(2), m = k.size(2);
  const NodeMask every_node{at::zeros({1, n, m}, q.options()).expand({b, n, m}),
                            at::ones({1, n, m}, q.options().dtype(at::kBool)).expand({b, n, m})};
  return glimpse(q, prepare_glimpse_keys(k, v), every_node, DecoderArithmetic::Fast);
}

}  // namespace

at::Tensor self_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v, DecoderArithmetic arithmetic,
                          bool fused_under_autograd) {
  const bool tracked = at::GradMode::is_enabled() && (q.requires_grad() || k.requires_grad() || v.requires_grad());
  if (arithmetic == DecoderArithmetic::Fast && !tracked) {
    auto out = fast_multi_head_attention(q, k, v);
    if (out.defined()) return out;
  }
  if (arithmetic == DecoderArithmetic::Fast && tracked && fused_under_autograd) {
    auto out = fused_attention_under_autograd(q, k, v);
    if (out.defined()) return out;
  }
  return multi_head_attention(q, k, v);
}

void set_attention_arithmetic(torch::nn::Module& model, DecoderArithmetic arithmetic, bool fused_under_autograd) {
  if (auto* self = dynamic_cast<AttentionArithmetic*>(&model)) self->set_attention_arithmetic(arithmetic, fused_under_autograd);
  for (const auto& module : model.modules(/*include_self=*/false)) {
    if (auto* layer = dynamic_cast<AttentionArithmetic*>(module.get())) {
      layer->set_attention_arithmetic(arithmetic, fused_under_autograd);
    }
  }
}

}  // namespace nco::model
