#include "models/glimpse.h"

#include <torch/torch.h>

#include <atomic>
#include <cmath>

#include "models/batched_gemm.h"
#include "models/blocks.h"
#include "models/kernels/masked_softmax.h"
#include "models/saved_activations.h"

namespace nco::model {

at::Tensor pointer_scores(const at::Tensor& state, const at::Tensor& keys) {
  // BLAS directly where the layouts allow (not under autograd): the arguments bmm would pass it.
  return batched_matmul_any(state, keys) / std::sqrt(static_cast<double>(state.size(2)));
}

namespace {

// A boolean mask as the scores' 0 / -inf; a float one is additive already.
at::Tensor as_additive_mask(const at::Tensor& mask) {
  return mask.scalar_type() == at::kBool ? additive_mask(mask) : mask;
}

std::atomic<bool> recomputing{true};

// The official code divides by the float32 tensor sqrt(d).
at::Tensor head_scale(int64_t d) { return torch::sqrt(torch::tensor(static_cast<float>(d))); }

// The plain operations after the score product: divide by sqrt(d), add the mask (both in place:
// the product's backward needs neither it nor its output), softmax over the nodes.
at::Tensor plain_softmax(at::Tensor& scores, const at::Tensor& mask, const at::Tensor& scale) {
  scores.div_(scale).add_(mask.unsqueeze(1));
  return torch::softmax(scores, 3);
}

// Whether the one-pass kernel gives this process's torch bits: checked once, on probes with
// row widths around the vector width, -inf masks and an inexact scale.
bool fused_softmax_matches_torch() {
  if (!kernels::masked_softmax_supported()) return false;
  const at::NoGradGuard no_grad;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(12345);
  for (const int64_t width : {3, 8, 13, 51, 101}) {
    for (const int64_t d : {16, 8}) {
      auto scores = torch::randn({2, 3, 5, width}, gen) * 7;
      auto allowed = torch::rand({2, 5, width}, gen) > 0.4;
      allowed.select(2, 0).fill_(true);
      const auto mask = torch::zeros({2, 5, width}).masked_fill_(~allowed, -INFINITY);
      auto plain_scores = scores.clone();
      const auto expected = plain_softmax(plain_scores, mask, head_scale(d));
      kernels::masked_softmax(scores.data_ptr<float>(), mask.data_ptr<float>(), 2, 3, 5, width, std::sqrt(static_cast<float>(d)));
      if (!torch::equal(scores, expected)) return false;
    }
  }
  return true;
}

bool use_fused_softmax() {
  static const bool matches = fused_softmax_matches_torch();
  return matches;
}

// The attention weights (B, H, P, M) as the plain path forms them: (q k^T) / sqrt(d) + mask,
// softmax over the nodes; where the one-pass kernel reproduces torch, in one pass per row.
at::Tensor attention_weights(const at::Tensor& q, const GlimpseKeys& keys, const at::Tensor& mask) {
  const int64_t b = q.size(0), h = q.size(1), n = q.size(2), d = q.size(3), m = keys.keys_t.size(3);
  auto scores = batched_matmul(q.reshape({b * h, n, d}), keys.keys_t.view({b * h, d, m})).view({b, h, n, m});
  if (!use_fused_softmax() || !mask.is_contiguous() || mask.scalar_type() != at::kFloat) {
    return plain_softmax(scores, mask, head_scale(d));
  }
  // sqrt is correctly rounded in float32 on both sides: the same divisor as head_scale's tensor.
  kernels::masked_softmax(scores.data_ptr<float>(), mask.data_ptr<float>(), b, h, n, m, std::sqrt(static_cast<float>(d)));
  return scores;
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

// Keeps q, the keys and either the attention weights, while the training step's budget for them
// lasts (saved_activations.h), or the mask (boolean where it was given so: a quarter of the float
// mask's memory), from which the backward recomputes the weights.
class RecomputingGlimpse : public torch::autograd::Function<RecomputingGlimpse> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& q, const at::Tensor& keys_t,
                            const at::Tensor& values, const at::Tensor& additive, const at::Tensor& kept) {
    const GlimpseKeys keys{keys_t, values};
    const auto weights = attention_weights(q, keys, additive);
    // Per byte, the weights save far less than the pointer's tanh (H times its size for about
    // the same time), so they may fill only half the budget: the pointer keeps the rest.
    const bool keep = SavedActivationBudget::reserve(weights.numel() * static_cast<int64_t>(sizeof(float)), 0.5);
    ctx->saved_data["kept_weights"] = keep;
    ctx->save_for_backward({q, keys_t, values, keep ? weights : kept});
    return combine_values(weights, keys);
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto& q = saved[0];
    const GlimpseKeys keys{saved[1], saved[2]};
    const int64_t b = q.size(0), h = q.size(1), n = q.size(2), d = q.size(3), m = keys.keys_t.size(3);
    // The forward's weights, kept or recomputed from its inputs: the same bits either way.
    const auto weights = (ctx->saved_data["kept_weights"].toBool() ? saved[3] : attention_weights(q, keys, as_additive_mask(saved[3])))
                             .view({b * h, n, m});
    // The output was weights @ values with the heads moved back and concatenated: undo that first.
    const auto grad_heads = grads[0].reshape({b, n, h, d}).transpose(1, 2).contiguous().view({b * h, n, d});
    const auto values = keys.values.view({b * h, m, d});
    const auto keys_t = keys.keys_t.view({b * h, d, m});
    // Every product reads its transposed operands in place (no copies).
    const auto grad_values = batched_matmul_any(weights.transpose(1, 2), grad_heads);
    const auto grad_weights = batched_matmul_any(grad_heads, values.transpose(1, 2));
    const auto grad_scores = torch::_softmax_backward_data(grad_weights, weights, 2, weights.scalar_type()).div_(head_scale(d));
    const auto grad_q = batched_matmul_any(grad_scores, keys_t.transpose(1, 2));
    const auto grad_keys_t = batched_matmul_any(q.reshape({b * h, n, d}).transpose(1, 2), grad_scores);
    return {grad_q.view({b, h, n, d}), grad_keys_t.view({b, h, d, m}), grad_values.view({b, h, m, d}), at::Tensor(), at::Tensor()};
  }
};

// The plain pointer expression (what the decoder always computed), in two halves: the tanh of
// the scaled scores, and the probabilities from it (clipped, masked, softmax).
at::Tensor pointer_tanh(const at::Tensor& state, const at::Tensor& keys) { return torch::tanh(pointer_scores(state, keys)); }

at::Tensor pointer_from_tanh(const at::Tensor& t, const at::Tensor& mask, double clip) { return torch::softmax(clip * t + mask, 2); }

at::Tensor plain_pointer(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& mask, double clip) {
  return pointer_from_tanh(pointer_tanh(state, keys), mask, clip);
}

// Keeps its inputs, the mask and, while the step's budget lasts, the tanh of the scores: the
// expensive half (a product over the embedding). The cheap half, the probabilities from the tanh,
// is recomputed in the backward either way.
class RecomputingPointer : public torch::autograd::Function<RecomputingPointer> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& state, const at::Tensor& keys,
                            const at::Tensor& additive, const at::Tensor& kept, double clip) {
    const auto t = pointer_tanh(state, keys);
    const bool keep = SavedActivationBudget::reserve(t.numel() * static_cast<int64_t>(sizeof(float)));
    ctx->saved_data["clip"] = clip;
    ctx->saved_data["kept_tanh"] = keep;
    if (keep) {
      ctx->save_for_backward({state, keys, kept, t});
    } else {
      ctx->save_for_backward({state, keys, kept});
    }
    return pointer_from_tanh(t, additive, clip);
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &state = saved[0], &keys = saved[1], &kept = saved[2];
    const double clip = ctx->saved_data["clip"].toDouble();
    const double scale = std::sqrt(static_cast<double>(state.size(2)));
    const auto t = ctx->saved_data["kept_tanh"].toBool() ? saved[3] : pointer_tanh(state, keys);
    // The forward's logits: + 0 where allowed (exact) and -inf elsewhere, so a kept boolean mask
    // fills in place instead of building its float form again.
    auto logits = clip * t;
    if (kept.scalar_type() == at::kBool) {
      logits.masked_fill_(kept.logical_not(), -INFINITY);
    } else {
      logits.add_(kept);
    }
    const auto probs = torch::softmax(logits, 2);
    const auto grad_logits = torch::_softmax_backward_data(grads[0], probs, 2, probs.scalar_type());
    const auto grad_scores = grad_logits * clip * (1 - t * t) / scale;
    const auto grad_state = batched_matmul_any(grad_scores, keys.transpose(1, 2));
    const auto grad_keys = batched_matmul_any(state.transpose(1, 2), grad_scores);
    return {grad_state, grad_keys, at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

}  // namespace

NodeMask NodeMask::of(const at::Tensor& mask) {
  if (mask.scalar_type() == at::kBool) return {additive_mask(mask), mask};
  return {mask, at::Tensor()};
}

at::Tensor pointer_probs(const at::Tensor& state, const at::Tensor& keys, const NodeMask& mask, double clip) {
  const bool tracked = at::GradMode::is_enabled() && (state.requires_grad() || keys.requires_grad());
  if (!tracked || !recomputing) return plain_pointer(state, keys, mask.additive, clip);
  return RecomputingPointer::apply(state, keys, mask.additive, mask.kept(), clip);
}

at::Tensor pointer_probs(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& mask, double clip) {
  return pointer_probs(state, keys, NodeMask::of(mask), clip);
}

GlimpseKeys prepare_glimpse_keys(const at::Tensor& k, const at::Tensor& v) {
  return {k.transpose(2, 3).contiguous(), v.contiguous()};
}

at::Tensor glimpse(const at::Tensor& q, const GlimpseKeys& keys, const NodeMask& mask) {
  const bool tracked =
      at::GradMode::is_enabled() && (q.requires_grad() || keys.keys_t.requires_grad() || keys.values.requires_grad());
  if (!tracked) return glimpse_forward(q, keys, mask.additive);
  if (!recomputing) {
    // The plain attention, for comparison: every intermediate recorded.
    return multi_head_attention(q, keys.keys_t.transpose(2, 3), keys.values, mask.additive);
  }
  return RecomputingGlimpse::apply(q, keys.keys_t, keys.values, mask.additive, mask.kept());
}

at::Tensor glimpse(const at::Tensor& q, const GlimpseKeys& keys, const at::Tensor& mask) {
  return glimpse(q, keys, NodeMask::of(mask));
}

bool glimpse_uses_fused_softmax() { return use_fused_softmax(); }

void set_recomputing_glimpse(bool on) { recomputing = on; }

}  // namespace nco::model
