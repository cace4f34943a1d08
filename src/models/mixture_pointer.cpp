#include "models/mixture_pointer.h"

#include <ATen/record_function.h>
#include <torch/types.h>
#include <torch/autograd.h>
#include <c10/core/InferenceMode.h>

#include <cmath>

#include "models/blocks.h"
#include "models/kernels/masked_softmax.h"

namespace nco::model {

at::Tensor plain_mixture_pointer_probs(const at::Tensor& per_expert, const at::Tensor& gates, const at::Tensor& additive,
                                       double clip, int64_t d) {
  const int64_t b = gates.size(0), p = gates.size(1), experts = gates.size(2);
  const auto scores = (per_expert.view({b, p, experts, -1}) * gates.view({b, p, experts, 1})).sum(2);
  return torch::softmax(clip * torch::tanh(scores / std::sqrt(static_cast<double>(d))) + additive, 2);
}

namespace {

float pointer_scale(int64_t d) { return static_cast<float>(std::sqrt(static_cast<double>(d))); }

// The one-pass forward into fresh (B, P, M) probabilities and, where `tanh` is defined, the
// tanh of the scaled gated sums. All operands contiguous float.
at::Tensor fused_forward(const at::Tensor& per_expert, const at::Tensor& gates, const at::Tensor& additive, double clip,
                         int64_t d, const at::Tensor& tanh) {
  RECORD_FUNCTION("nco::mixture_pointer", std::vector<c10::IValue>({per_expert, gates}));
  const int64_t b = gates.size(0), p = gates.size(1), experts = gates.size(2), m = additive.size(2);
  auto probs = at::empty({b, p, m}, per_expert.options());
  kernels::mixture_pointer_softmax_saving(per_expert.data_ptr<float>(), gates.data_ptr<float>(), experts, probs.data_ptr<float>(),
                                          tanh.defined() ? tanh.data_ptr<float>() : nullptr, additive.data_ptr<float>(), b * p, m,
                                          pointer_scale(d), static_cast<float>(clip));
  return probs;
}

// The gated sum's backward from the raw scores' gradient (B, P, M), as autograd differentiates
// (x * g).sum(experts): x's gradient the scores' times each gate, g's the sum over the nodes of
// the scores' gradient times x (the same products and the same reduction, so the same bits).
torch::autograd::tensor_list gated_sum_backward(const at::Tensor& grad_scores, const at::Tensor& per_expert,
                                                const at::Tensor& gates) {
  const int64_t b = gates.size(0), p = gates.size(1), experts = gates.size(2);
  const auto g = grad_scores.unsqueeze(2);
  const auto grad_per_expert = (g * gates.view({b, p, experts, 1})).view(per_expert.sizes());
  const auto grad_gates = (g * per_expert.view({b, p, experts, -1})).sum(3);
  return {grad_per_expert, grad_gates};
}

class FusedMixturePointer : public torch::autograd::Function<FusedMixturePointer> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& per_expert, const at::Tensor& gates,
                            const at::Tensor& additive, double clip, int64_t d) {
    const auto tanh = at::empty_like(additive);
    const auto probs = fused_forward(per_expert, gates, additive, clip, d, tanh);
    ctx->saved_data["clip"] = clip;
    ctx->saved_data["d"] = d;
    // What autograd would keep of the tensor operations: the softmax's output, the tanh's, and
    // the gated sum's operands (not the (B, P, E, M) products it would also have made).
    ctx->save_for_backward({per_expert, gates, tanh, probs});
    return probs;
  }

  // Autograd's own backward of the tensor operations, node by node: softmax, the clip (a product
  // with a scalar), tanh, the scale (a division by a scalar), then the gated sum.
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &per_expert = saved[0], &gates = saved[1], &tanh = saved[2], &probs = saved[3];
    const double clip = ctx->saved_data["clip"].toDouble();
    const int64_t d = ctx->saved_data["d"].toInt();
    const auto grad_logits = at::_softmax_backward_data(grads[0], probs, 2, probs.scalar_type());
    const auto grad_tanh = grad_logits * clip;
    const auto grad_scores = at::tanh_backward(grad_tanh, tanh) / std::sqrt(static_cast<double>(d));
    const auto g = gated_sum_backward(grad_scores, per_expert, gates);
    return {g[0], g[1], at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

bool fused_applies(const at::Tensor& per_expert, const at::Tensor& gates, const NodeMask& mask) {
  const bool floats = per_expert.scalar_type() == at::kFloat && gates.scalar_type() == at::kFloat &&
                      mask.additive.scalar_type() == at::kFloat;
  // Shapes the kernel relies on (elsewhere the tensor operations run, and report a mismatch).
  if (!floats || gates.dim() != 3 || per_expert.dim() != 3 || mask.additive.dim() != 3) return false;
  for (const int64_t dim : {0, 1}) {
    if (per_expert.size(dim) != gates.size(dim) || mask.additive.size(dim) != gates.size(dim)) return false;
  }
  return per_expert.size(2) == gates.size(2) * mask.additive.size(2);
}

at::Tensor fused_probs(const at::Tensor& per_expert, const at::Tensor& gates, const NodeMask& mask, double clip, int64_t d) {
  const auto x = per_expert.contiguous(), g = gates.contiguous(), additive = mask.additive.contiguous();
  const bool tracked = at::GradMode::is_enabled() && (x.requires_grad() || g.requires_grad());
  if (!tracked) return fused_forward(x, g, additive, clip, d, at::Tensor());
  return FusedMixturePointer::apply(x, g, additive, clip, d);
}

// Random top-k gates of `experts` per row, exact zeros elsewhere, as the MoE router makes them.
at::Tensor probe_gates(at::Generator& gen, int64_t b, int64_t p, int64_t experts, int64_t k) {
  const auto logits = torch::randn({b * p, experts}, gen);
  const auto [values, indices] = logits.topk(k, 1);
  return torch::zeros_like(logits).scatter(1, indices, torch::softmax(values, 1)).view({b, p, experts});
}

// Both directions against the tensor operations, at the decoder's width, both mask kinds, top 1
// and top 2 of 4 experts.
bool fused_matches_plain() {
  if (!pointer_uses_fused_forward()) return false;  // the pointer's one-pass softmax matches torch's
  // The probe differentiates: it may run first inside an evaluation's inference mode or no-grad scope.
  const c10::InferenceMode not_inference(false);
  const at::AutoGradMode grad_mode(true);
  auto gen = at::make_generator<at::CPUGeneratorImpl>(8642);
  for (const int64_t n : {3, 20, 50, 101}) {
    for (const int64_t k : {1, 2}) {
      const int64_t b = 2, experts = 4, m = n + 1, d = 128;
      const auto per_expert = (torch::randn({b, n, experts * m}, gen) * 30).requires_grad_(true);
      const auto gates = probe_gates(gen, b, n, experts, k).requires_grad_(true);
      auto allowed = torch::rand({b, n, m}, gen) > 0.3;
      allowed.select(2, 0).fill_(true);
      const auto grad = torch::randn({b, n, m}, gen);
      for (const bool boolean : {true, false}) {
        const NodeMask mask = boolean ? NodeMask::of(allowed) : NodeMask::of(additive_mask(allowed));
        const auto expected = plain_mixture_pointer_probs(per_expert, gates, mask.additive, 10.0, d);
        const auto got = fused_probs(per_expert, gates, mask, 10.0, d);
        if (!torch::equal(got, expected)) return false;
        const auto ge = torch::autograd::grad({expected}, {per_expert, gates}, {grad});
        const auto gg = torch::autograd::grad({got}, {per_expert, gates}, {grad});
        if (!torch::equal(ge[0], gg[0]) || !torch::equal(ge[1], gg[1])) return false;
      }
    }
  }
  return true;
}

}  // namespace

bool mixture_pointer_uses_fused() {
  static const bool matches = fused_matches_plain();
  return matches;
}

at::Tensor mixture_pointer_probs(const at::Tensor& per_expert, const at::Tensor& gates, const NodeMask& mask, double clip,
                                 int64_t d, int64_t topk) {
  if (topk <= 2 && fused_applies(per_expert, gates, mask) && mixture_pointer_uses_fused()) {
    return fused_probs(per_expert, gates, mask, clip, d);
  }
  return plain_mixture_pointer_probs(per_expert, gates, mask.additive, clip, d);
}

}  // namespace nco::model
