#include "models/glimpse.h"

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/autograd.h>

#include <cmath>

#include "models/batched_gemm.h"
#include "models/blocked_decoder.h"
#include "models/blocks.h"
#include "models/fast_decoder.h"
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


// The official code divides by the float32 tensor sqrt(d).
at::Tensor head_scale(int64_t d) { return torch::sqrt(torch::tensor(static_cast<float>(d))); }

// The plain operations after the score product: divide by sqrt(d), add the mask (both in place:
// the product's backward needs neither it nor its output), softmax over the nodes.
at::Tensor plain_softmax(at::Tensor& scores, const at::Tensor& mask, const at::Tensor& scale) {
  scores.div_(scale).add_(mask.unsqueeze(1));
  return torch::softmax(scores, 3);
}

// The probes' masks: about 30 % of the nodes hidden at random, never the first (no row is all -inf).
at::Tensor probe_allowed(at::Generator& gen, int64_t b, int64_t p, int64_t m) {
  auto allowed = torch::rand({b, p, m}, gen) > 0.3;
  allowed.select(2, 0).fill_(true);
  return allowed;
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
      const auto allowed = probe_allowed(gen, 2, 5, width);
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

at::Tensor unblocked_forward(const at::Tensor& q, const GlimpseKeys& keys, const at::Tensor& mask) {
  return combine_values(attention_weights(q, keys, mask), keys);
}

// Whether the blocked glimpse (blocked_decoder.h) gives the unblocked path's bits in this process
// (its BLAS): checked once, on probes at the decoder's shapes from N = 20 to N = 1000 with blocks
// of 48 rows and a rest of 1 or 4 (the products' bits must not depend on how many rows BLAS sees at once).
bool blocked_matches_unblocked() {
  if (!use_fused_softmax()) return false;
  const at::NoGradGuard no_grad;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(4321);
  struct Probe {
    int64_t p, m, block_floats;
  };
  for (const Probe probe : {Probe{20, 21, 0}, Probe{50, 51, 0}, Probe{100, 101, 0}, Probe{97, 98, 300}, Probe{100, 101, 505},
                            Probe{1000, 1001, 0}}) {
    const int64_t b = 2, h = 2, d = 16;
    const auto q = torch::randn({b, probe.p, h, d}, gen).transpose(1, 2);  // reshape_by_heads' layout
    const GlimpseKeys keys = prepare_glimpse_keys(torch::randn({b, h, probe.m, d}, gen), torch::randn({b, h, probe.m, d}, gen));
    const auto mask = additive_mask(probe_allowed(gen, b, probe.p, probe.m));
    const auto blocked = blocked_glimpse(q, keys.keys_t, keys.values, mask, probe.block_floats);
    if (!blocked.defined() || !torch::equal(blocked, unblocked_forward(q, keys, mask))) return false;
  }
  return true;
}

bool use_blocked() {
  static const bool matches = blocked_matches_unblocked();
  return matches;
}

// Without autograd: blocked where that is proven to give the same bits. Measured faster at every
// decoder shape from N = 50 to 1000 (1.04x to 1.27x, docs/PERFORMANCE.md), not only where the
// scores outgrow the cache: the softmax finds each head's scores in cache either way.
at::Tensor glimpse_forward(const at::Tensor& q, const GlimpseKeys& keys, const at::Tensor& mask) {
  if (use_blocked()) {
    auto out = blocked_glimpse(q, keys.keys_t, keys.values, mask);
    if (out.defined()) return out;
  }
  return unblocked_forward(q, keys, mask);
}

// Keeps q, the keys and either the attention weights, while the training step's budget for them
// lasts (saved_activations.h), or the mask (boolean where it was given so: a quarter of the float
// mask's memory), from which the backward recomputes the weights.
//
// `fast` (train.fast_attention, where this CPU runs the kernels): the forward is nco's fused
// glimpse, which writes out the weights where they are kept, and the backward is the fused kernel
// of fast_decoder.h from the weights (kept, or recomputed at the official bits): the same
// gradients to float round-off.
// The fused backward reads the keys node by node and the values transposed (keys_rows, values_t:
// GlimpseBackwardOperands, laid out once per rollout where the decoder prepared them) and returns
// the values' gradient in values_t's layout: autograd carries it back to the values through
// values_t's transposing copy, once per rollout instead of once per step. Each step's gradient is
// the same either way, and so is their sum. Without those layouts (`laid_out` false) keys_rows and
// values_t are keys_t and values again, as placeholders (a custom function's tensor arguments
// must be defined), and read by nothing.
class RecomputingGlimpse : public torch::autograd::Function<RecomputingGlimpse> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& q, const at::Tensor& keys_t,
                            const at::Tensor& values, const at::Tensor& keys_rows, const at::Tensor& values_t,
                            const at::Tensor& additive, const at::Tensor& kept, bool fast, bool laid_out) {
    const GlimpseKeys keys{keys_t, values, {}, {}};
    ctx->saved_data["laid_out"] = laid_out;
    const int64_t row = fast ? fast_glimpse_weights_row(keys_t.size(3)) : keys_t.size(3);
    const int64_t weight_bytes = q.size(0) * q.size(1) * q.size(2) * row * static_cast<int64_t>(sizeof(float));
    // Per byte, the weights save far less than the pointer's tanh (H times its size for about
    // the same time), so they may fill only half the budget: the pointer keeps the rest.
    const bool keep = SavedActivationBudget::reserve(weight_bytes, 0.5);
    ctx->saved_data["kept_weights"] = keep;
    ctx->saved_data["fast"] = fast;
    if (!keep && fast) {
      auto out = fast_glimpse(q, keys_t, values, additive);
      if (out.defined()) {
        ctx->save_for_backward({q, keys_t, values, kept, keys_rows, values_t});
        return out;
      }
    }
    if (keep && fast) {
      // The fused forward writes the weights out for the fused backward.
      auto [out, weights] = fast_glimpse_with_weights(q, keys_t, values, additive);
      if (out.defined()) {
        ctx->save_for_backward({q, keys_t, values, weights, keys_rows, values_t});
        return out;
      }
    }
    if (!keep && use_blocked()) {
      // Weights not kept need not be written out at all: the blocked forward, the same bits.
      auto out = blocked_glimpse(q, keys_t, values, additive);
      if (out.defined()) {
        ctx->save_for_backward({q, keys_t, values, kept, keys_rows, values_t});
        return out;
      }
    }
    const auto weights = attention_weights(q, keys, additive);
    ctx->save_for_backward({q, keys_t, values, keep ? weights : kept, keys_rows, values_t});
    return combine_values(weights, keys);
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto& q = saved[0];
    const GlimpseKeys keys{saved[1], saved[2], {}, {}};
    const int64_t b = q.size(0), h = q.size(1), n = q.size(2), d = q.size(3), m = keys.keys_t.size(3);
    // The forward's weights, kept or recomputed from its inputs: the same bits either way (in the
    // fast arithmetic by the fused forward that made the kept ones), so which steps the budget
    // keeps, which may differ between runs when shards race for it, changes no number.
    const bool fast = ctx->saved_data["fast"].toBool();
    at::Tensor forward_weights;
    if (ctx->saved_data["kept_weights"].toBool()) {
      forward_weights = saved[3];
    } else if (fast) {
      forward_weights = fast_glimpse_weights(q, keys.keys_t, keys.values, as_additive_mask(saved[3]));
    }
    if (!forward_weights.defined()) forward_weights = attention_weights(q, keys, as_additive_mask(saved[3]));
    const at::Tensor none;
    if (fast && ctx->saved_data["laid_out"].toBool()) {
      const auto g = fast_glimpse_backward(q, GlimpseBackwardOperands{saved[4], saved[5]}, forward_weights,
                                           grads[0].contiguous());
      if (!g.empty()) return {g[0], g[1], none, none, g[2], none, none, none, none};
    } else if (fast) {
      const auto g = fast_glimpse_backward(q, keys.keys_t, keys.values, forward_weights, grads[0].contiguous());
      if (!g.empty()) return {g[0], g[1], g[2], none, none, none, none, none, none};
    }
    const auto weights = forward_weights.reshape({b * h, n, m});  // fused weights come in padded rows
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
    return {grad_q.view({b, h, n, d}), grad_keys_t.view({b, h, d, m}), grad_values.view({b, h, m, d}), none, none, none, none,
            none, none};
  }
};

// The plain pointer expression (what the decoder always computed), in two halves: the tanh of
// the scaled scores, and the probabilities from it (clipped, masked, softmax).
// A node bias (B, 1, M) joins the product before the scale (a folded head combine's bias term).
at::Tensor pointer_tanh(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& node_bias = {}) {
  if (!node_bias.defined()) return torch::tanh(pointer_scores(state, keys));
  return torch::tanh((batched_matmul_any(state, keys) + node_bias) / std::sqrt(static_cast<double>(state.size(2))));
}

at::Tensor pointer_from_tanh(const at::Tensor& t, const at::Tensor& mask, double clip) { return torch::softmax(clip * t + mask, 2); }

at::Tensor plain_pointer(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& mask, double clip,
                         const at::Tensor& node_bias = {}) {
  return pointer_from_tanh(pointer_tanh(state, keys, node_bias), mask, clip);
}

// Whether the one-pass pointer (blocked_decoder.h) gives the plain expression's bits in this
// process (torch's tanh and softmax): checked once, like the glimpse, at the decoder's width d = 128.
bool fused_pointer_matches_plain() {
  if (!kernels::masked_softmax_supported()) return false;
  const at::NoGradGuard no_grad;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(2468);
  for (const int64_t n : {3, 20, 50, 101, 1000}) {
    const int64_t b = 2, d = 128;
    const auto state = torch::randn({b, n, d}, gen) * 3;
    const auto keys = torch::randn({b, n + 1, d}, gen).transpose(1, 2);  // the encoder's output, transposed
    const auto mask = additive_mask(probe_allowed(gen, b, n, n + 1));
    const auto fused = fused_pointer(state, keys, mask, 10.0);
    if (!fused.defined() || !torch::equal(fused, plain_pointer(state, keys, mask, 10.0))) return false;
  }
  return true;
}

bool use_fused_pointer() {
  static const bool matches = fused_pointer_matches_plain();
  return matches;
}

// The backward's chain from the probabilities' gradient to the raw scores' (softmax backward,
// then through clip * tanh(. / scale)), as torch's separate operations compute it.
at::Tensor plain_pointer_score_gradient(const at::Tensor& t, const at::Tensor& kept, const at::Tensor& grad, double clip,
                                        double scale) {
  // The forward's logits: + 0 where allowed (exact) and -inf elsewhere, so a kept boolean mask
  // fills in place instead of building its float form again.
  auto logits = clip * t;
  if (kept.scalar_type() == at::kBool) {
    logits.masked_fill_(kept.logical_not(), -INFINITY);
  } else {
    logits.add_(kept);
  }
  const auto probs = torch::softmax(logits, 2);
  const auto grad_logits = torch::_softmax_backward_data(grad, probs, 2, probs.scalar_type());
  return grad_logits * clip * (1 - t * t) / scale;
}

// Whether the training pointer's one-pass forward (with a node bias, keeping the tanh) and its
// one-pass backward give the plain expressions' bits in this process, and with which sum of the
// softmax backward (kernels/masked_softmax.h: a LibTorch compiled with floating-point contraction
// fuses its products into the sum): checked once on probes at the decoder's width, both key
// layouts, both mask kinds.
struct TrainingPointer {
  bool usable = false;
  bool contracted_sum = false;
};

TrainingPointer probe_training_pointer() {
  if (!use_fused_pointer()) return {};
  const at::NoGradGuard no_grad;
  bool forward = true, plain_sum = true, contracted_sum = true;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(1357);
  for (const int64_t n : {3, 20, 50, 101}) {
    const int64_t b = 2, d = 128, m = n + 1;
    const auto state = torch::randn({b, n, d}, gen) * 3;
    const auto allowed = probe_allowed(gen, b, n, m);
    const auto mask = additive_mask(allowed);
    const auto bias = torch::randn({b, 1, m}, gen);
    const auto grad = torch::randn({b, n, m}, gen);
    const double scale = std::sqrt(static_cast<double>(d));
    for (const bool transposed : {false, true}) {
      const auto keys = transposed ? torch::randn({b, m, d}, gen).transpose(1, 2) : torch::randn({b, d, m}, gen);
      for (const bool biased : {false, true}) {
        const auto node_bias = biased ? bias : at::Tensor();
        const auto fused = fused_pointer_saving(state, keys, node_bias, mask, 10.0, true);
        forward = forward && fused.probs.defined() && torch::equal(fused.probs, plain_pointer(state, keys, mask, 10.0, node_bias)) &&
                  torch::equal(fused.tanh, pointer_tanh(state, keys, node_bias));
        if (!forward) return {};
        for (const auto& kept : {allowed, mask}) {
          const auto expected = plain_pointer_score_gradient(fused.tanh, kept, grad, 10.0, scale);
          for (const bool contracted : {false, true}) {
            bool& still = contracted ? contracted_sum : plain_sum;
            const auto got = fused_pointer_score_gradient(fused.tanh, kept, grad, 10.0, d, contracted);
            still = still && got.defined() && torch::equal(got, expected);
          }
        }
      }
    }
  }
  if (!plain_sum && !contracted_sum) return {};
  return {true, !plain_sum};
}

const TrainingPointer& training_pointer() {
  static const TrainingPointer probed = probe_training_pointer();
  return probed;
}

bool use_fused_training_pointer() { return training_pointer().usable; }

// Keeps its inputs, the mask and, while the step's budget lasts, the tanh of the scores: the
// expensive half (a product over the embedding). The cheap half, the probabilities from the tanh,
// is recomputed in the backward either way.
//
// `fast` (train.fast_pointer): nco's fused kernel (fast_decoder.h) instead, keeping its tanh and
// its probabilities while the budget lasts (else the backward runs the kernel again, which gives
// the forward's bits), and the backward's score gradient from those two without an exponential.
//
// With a node bias (a folded head combine's, decoder.h) the same, as a second Function: autograd
// takes no undefined inputs, and the bias has a gradient of its own.
at::Tensor pointer_forward_saving(torch::autograd::AutogradContext* ctx, const at::Tensor& state, const at::Tensor& keys,
                                  const at::Tensor& node_bias, const at::Tensor& additive, const at::Tensor& kept, double clip,
                                  bool fast) {
  const int64_t tanh_bytes = state.size(0) * state.size(1) * keys.size(2) * static_cast<int64_t>(sizeof(float));
  FastPointer fused;
  if (fast) {
    const bool keep = SavedActivationBudget::reserve(2 * tanh_bytes);
    fused = fast_pointer_saving(state, keys, node_bias, additive, clip, keep);
    if (fused.probs.defined()) {
      ctx->saved_data["clip"] = clip;
      ctx->saved_data["kept_tanh"] = keep;
      ctx->saved_data["fast"] = true;
      std::vector<at::Tensor> saved{state, keys, kept};  // the boolean mask where there is one: a quarter of the float one
      if (keep) {
        saved.push_back(fused.tanh);
        saved.push_back(fused.probs);
      }
      if (node_bias.defined()) saved.push_back(node_bias);
      ctx->save_for_backward(saved);
      return fused.probs;
    }
  }
  const bool keep = SavedActivationBudget::reserve(tanh_bytes);
  ctx->saved_data["clip"] = clip;
  ctx->saved_data["kept_tanh"] = keep;
  ctx->saved_data["fast"] = false;
  std::vector<at::Tensor> saved{state, keys, kept};
  // One pass per row where it gives the plain bits (probed), else the tensor operations.
  FusedPointer official;
  if (use_fused_training_pointer()) official = fused_pointer_saving(state, keys, node_bias, additive, clip, keep);
  const auto t = official.probs.defined() ? official.tanh : pointer_tanh(state, keys, node_bias);
  if (keep) saved.push_back(t);
  if (node_bias.defined()) saved.push_back(node_bias);
  ctx->save_for_backward(saved);
  return official.probs.defined() ? official.probs : pointer_from_tanh(t, additive, clip);
}

// The gradient of the scores state . keys + node_bias under train.fast_pointer.
at::Tensor fast_score_gradient(torch::autograd::AutogradContext* ctx, const torch::autograd::variable_list& saved,
                               const at::Tensor& grad, const at::Tensor& node_bias) {
  const auto &state = saved[0], &keys = saved[1];
  const double clip = ctx->saved_data["clip"].toDouble();
  FastPointer kept;
  if (ctx->saved_data["kept_tanh"].toBool()) {
    kept.tanh = saved[3];
    kept.probs = saved[4];
  } else {
    kept = fast_pointer_saving(state, keys, node_bias, as_additive_mask(saved[2]), clip, true);
  }
  auto g = fast_pointer_score_gradient(kept.probs, kept.tanh, grad.contiguous(), clip, state.size(2));
  TORCH_INTERNAL_ASSERT(g.defined(), "the fast pointer's backward refused the forward's own operands");
  return g;
}

// The gradients of the state, the keys and (where given) the node bias.
torch::autograd::tensor_list pointer_backward(torch::autograd::AutogradContext* ctx, const at::Tensor& grad, bool biased) {
  const auto saved = ctx->get_saved_variables();
  const auto &state = saved[0], &keys = saved[1];
  const auto node_bias = biased ? saved.back() : at::Tensor();
  at::Tensor grad_scores;
  if (ctx->saved_data["fast"].toBool()) {
    grad_scores = fast_score_gradient(ctx, saved, grad, node_bias);
  } else {
    const auto& kept = saved[2];
    const bool kept_tanh = ctx->saved_data["kept_tanh"].toBool();
    const double clip = ctx->saved_data["clip"].toDouble();
    const double scale = std::sqrt(static_cast<double>(state.size(2)));
    const auto t = kept_tanh ? saved[3] : pointer_tanh(state, keys, node_bias);
    if (use_fused_training_pointer()) {
      grad_scores = fused_pointer_score_gradient(t, kept, grad.contiguous(), clip, state.size(2), training_pointer().contracted_sum);
    }
    if (!grad_scores.defined()) grad_scores = plain_pointer_score_gradient(t, kept, grad, clip, scale);
  }
  const auto grad_state = batched_matmul_any(grad_scores, keys.transpose(1, 2));
  const auto grad_keys = batched_matmul_any(state.transpose(1, 2), grad_scores);
  return {grad_state, grad_keys, biased ? grad_scores.sum(1, true) : at::Tensor()};
}

class RecomputingPointer : public torch::autograd::Function<RecomputingPointer> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& state, const at::Tensor& keys,
                            const at::Tensor& additive, const at::Tensor& kept, double clip, bool fast) {
    return pointer_forward_saving(ctx, state, keys, at::Tensor(), additive, kept, clip, fast);
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::tensor_list grads) {
    const auto g = pointer_backward(ctx, grads[0], false);
    return {g[0], g[1], at::Tensor(), at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

class RecomputingBiasedPointer : public torch::autograd::Function<RecomputingBiasedPointer> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& state, const at::Tensor& keys,
                            const at::Tensor& node_bias, const at::Tensor& additive, const at::Tensor& kept, double clip,
                            bool fast) {
    return pointer_forward_saving(ctx, state, keys, node_bias, additive, kept, clip, fast);
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::tensor_list grads) {
    const auto g = pointer_backward(ctx, grads[0], true);
    return {g[0], g[1], g[2], at::Tensor(), at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

}  // namespace

NodeMask NodeMask::of(const at::Tensor& mask) {
  if (mask.scalar_type() == at::kBool) return {additive_mask(mask), mask};
  return {mask, at::Tensor()};
}

at::Tensor pointer_probs(const at::Tensor& state, const at::Tensor& keys, const NodeMask& mask, double clip,
                         const at::Tensor& node_bias, DecoderArithmetic arithmetic, bool fast_under_autograd) {
  const bool tracked = at::GradMode::is_enabled() &&
                       (state.requires_grad() || keys.requires_grad() || (node_bias.defined() && node_bias.requires_grad()));
  if (arithmetic == DecoderArithmetic::Reference) return plain_pointer(state, keys, mask.additive, clip, node_bias);
  if (!tracked && arithmetic == DecoderArithmetic::Fast) {
    auto out = fast_pointer(state, keys, node_bias, mask.additive, clip);
    if (out.defined()) return out;
  }
  if (!tracked && !node_bias.defined() && use_fused_pointer()) {
    auto out = fused_pointer(state, keys, mask.additive, clip);
    if (out.defined()) return out;
  }
  if (!tracked) return plain_pointer(state, keys, mask.additive, clip, node_bias);
  const bool fast = fast_under_autograd && arithmetic == DecoderArithmetic::Fast && fast_attention_available();
  if (node_bias.defined()) return RecomputingBiasedPointer::apply(state, keys, node_bias, mask.additive, mask.kept(), clip, fast);
  return RecomputingPointer::apply(state, keys, mask.additive, mask.kept(), clip, fast);
}

at::Tensor pointer_probs(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& mask, double clip,
                         const at::Tensor& node_bias) {
  return pointer_probs(state, keys, NodeMask::of(mask), clip, node_bias);
}

GlimpseKeys prepare_glimpse_keys(const at::Tensor& k, const at::Tensor& v, bool fused_backward) {
  GlimpseKeys keys{k.transpose(2, 3).contiguous(), v.contiguous(), {}, {}};
  if (fused_backward && fused_backward_available()) {
    const auto operands = glimpse_backward_operands(keys.keys_t, keys.values);
    keys.backward_keys = operands.keys;
    keys.backward_values_t = operands.values_t;
  }
  return keys;
}

at::Tensor glimpse(const at::Tensor& q, const GlimpseKeys& keys, const NodeMask& mask, DecoderArithmetic arithmetic) {
  const bool tracked =
      at::GradMode::is_enabled() && (q.requires_grad() || keys.keys_t.requires_grad() || keys.values.requires_grad());
  if (!tracked && arithmetic == DecoderArithmetic::Fast) {
    auto out = fast_glimpse(q, keys.keys_t, keys.values, mask.additive);
    if (out.defined()) return out;
  }
  if (arithmetic == DecoderArithmetic::Reference) {
    // The plain attention: every intermediate recorded, nothing blocked.
    return multi_head_attention(q, keys.keys_t.transpose(2, 3), keys.values, mask.additive);
  }
  if (!tracked) return glimpse_forward(q, keys, mask.additive);
  const bool fast = arithmetic == DecoderArithmetic::Fast && fast_attention_available();
  GlimpseBackwardOperands operands{keys.backward_keys, keys.backward_values_t};
  if (fast && !operands.values_t.defined() && fused_backward_available()) {
    // Keys prepared for this call only (the encoders' self-attention): laid out here.
    operands = glimpse_backward_operands(keys.keys_t, keys.values);
  }
  const bool laid_out = fast && operands.values_t.defined();
  return RecomputingGlimpse::apply(q, keys.keys_t, keys.values, laid_out ? operands.keys : keys.keys_t,
                                   laid_out ? operands.values_t : keys.values, mask.additive, mask.kept(), fast, laid_out);
}

at::Tensor glimpse(const at::Tensor& q, const GlimpseKeys& keys, const at::Tensor& mask) {
  return glimpse(q, keys, NodeMask::of(mask));
}

bool glimpse_uses_fused_softmax() { return use_fused_softmax(); }

bool glimpse_uses_blocked_forward() { return use_blocked(); }

bool pointer_uses_fused_forward() { return use_fused_pointer(); }

bool pointer_uses_fused_training() { return use_fused_training_pointer(); }

bool pointer_softmax_sum_contracted() { return training_pointer().contracted_sum; }

}  // namespace nco::model
