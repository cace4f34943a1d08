#include "models/glimpse.h"

#include <torch/torch.h>

#include <atomic>
#include <cmath>

#include "models/batched_gemm.h"
#include "models/blocks.h"

namespace nco::model {

namespace {

std::atomic<bool> recomputing{true};

// The official code divides by the float32 tensor sqrt(d).
at::Tensor head_scale(int64_t d) { return torch::sqrt(torch::tensor(static_cast<float>(d))); }

// The attention weights (B, H, P, M) as the plain path forms them: (q k^T) / sqrt(d) + mask,
// softmax over the nodes. The division and the mask are applied in place on the product (the
// same operations, so the same bits, without two more (B, H, P, M) tensors per step). In
// training the in-place steps are safe: the product's backward needs neither it nor its output.
at::Tensor attention_weights(const at::Tensor& q, const GlimpseKeys& keys, const at::Tensor& mask) {
  const int64_t b = q.size(0), h = q.size(1), n = q.size(2), d = q.size(3), m = keys.keys_t.size(3);
  auto scores = batched_matmul(q.reshape({b * h, n, d}), keys.keys_t.view({b * h, d, m})).view({b, h, n, m});
  scores.div_(head_scale(d)).add_(mask.unsqueeze(1));
  return torch::softmax(scores, 3);
}

// weights (B, H, P, M) @ values -> (B, P, H*d).
at::Tensor combine_values(const at::Tensor& weights, const GlimpseKeys& keys) {
  const int64_t b = weights.size(0), h = weights.size(1), n = weights.size(2), m = weights.size(3);
  const int64_t d = keys.values.size(3);
  const auto out = batched_matmul(weights.view({b * h, n, m}), keys.values.view({b * h, m, d}));
  return out.view({b, h, n, d}).transpose(1, 2).reshape({b, n, h * d});
}

at::Tensor glimpse_forward(const at::Tensor& q, const GlimpseKeys& keys, const at::Tensor& mask) {
  return combine_values(attention_weights(q, keys, mask), keys);
}

// Keeps q, the keys and the mask; recomputes the weights in backward.
class RecomputingGlimpse : public torch::autograd::Function<RecomputingGlimpse> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& q, const at::Tensor& keys_t,
                            const at::Tensor& values, const at::Tensor& mask) {
    ctx->save_for_backward({q, keys_t, values, mask});
    return glimpse_forward(q, {keys_t, values}, mask);
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &q = saved[0], &mask = saved[3];
    const GlimpseKeys keys{saved[1], saved[2]};
    const int64_t b = q.size(0), h = q.size(1), n = q.size(2), d = q.size(3);
    const auto weights = attention_weights(q, keys, mask);
    // The output was weights @ values with the heads moved back and concatenated: undo that first.
    const auto grad_heads = grads[0].reshape({b, n, h, d}).transpose(1, 2);
    const auto grad_values = torch::matmul(weights.transpose(2, 3), grad_heads);
    const auto grad_weights = torch::matmul(grad_heads, keys.values.transpose(2, 3));
    const auto grad_scores = torch::_softmax_backward_data(grad_weights, weights, 3, weights.scalar_type()) / head_scale(d);
    const auto grad_q = torch::matmul(grad_scores, keys.keys_t.transpose(2, 3));
    const auto grad_keys_t = torch::matmul(q.transpose(2, 3), grad_scores);
    return {grad_q, grad_keys_t, grad_values, at::Tensor()};
  }
};

}  // namespace

GlimpseKeys prepare_glimpse_keys(const at::Tensor& k, const at::Tensor& v) {
  return {k.transpose(2, 3).contiguous(), v.contiguous()};
}

at::Tensor glimpse(const at::Tensor& q, const GlimpseKeys& keys, const at::Tensor& additive_mask) {
  const bool tracked =
      at::GradMode::is_enabled() && (q.requires_grad() || keys.keys_t.requires_grad() || keys.values.requires_grad());
  if (!tracked) return glimpse_forward(q, keys, additive_mask);
  if (!recomputing) {
    // The plain attention, for comparison: every intermediate recorded.
    return multi_head_attention(q, keys.keys_t.transpose(2, 3), keys.values, additive_mask);
  }
  return RecomputingGlimpse::apply(q, keys.keys_t, keys.values, additive_mask);
}

void set_recomputing_glimpse(bool on) { recomputing = on; }

}  // namespace nco::model
