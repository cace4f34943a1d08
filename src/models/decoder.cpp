#include "models/decoder.h"

#include <torch/torch.h>

#include <cmath>

#include "core/error.h"

namespace nco::model {

DecoderImpl::DecoderImpl(const DecoderOptions& o) : options_(o) {
  const int64_t d = o.embedding;
  // Registration order = the official state-dict order: query layers, Wk, Wv, the combine.
  context_ = make_context_module(o.strategy.context, *this, d, o.context_width);
  Wk = register_module("Wk", linear_no_bias(d, d));
  Wv = register_module("Wv", linear_no_bias(d, d));
  if (o.combine == "dense") {
    multi_head_combine_ = register_module("multi_head_combine", torch::nn::Linear(d, d));
  } else if (o.combine == "moe") {
    moe_combine_ = register_module("multi_head_combine", MoE(MoEOptions{d, d, o.experts, o.topk, 0, false}));
  } else if (o.combine == "light") {
    dense_or_moe = register_module("dense_or_moe", linear_no_bias(d, 2));
    moe_combine_ = register_module("multi_head_combine_moe", MoE(MoEOptions{d, d, o.experts, o.topk, 0, false}));
    light_dense_ = register_module("multi_head_combine_dense", torch::nn::Linear(d, d));
  } else {
    throw ConfigError("unknown decoder combine '" + o.combine + "': expected dense, moe or light");
  }
  if (o.idt) attr_mapping = register_module("attr_mapping", linear_no_bias(o.context_width, d));
  if (o.feed_forward) feed_forward = register_module("feed_forward", FeedForward(d, o.ff_hidden));
}

void DecoderImpl::set_kv(const at::Tensor& encoded) {
  k_ = reshape_by_heads(Wk(encoded), options_.heads);
  v_ = reshape_by_heads(Wv(encoded), options_.heads);
  pointer_keys_ = encoded.transpose(1, 2);
}

void DecoderImpl::begin_rollout(c10::optional<at::Generator> gen) {
  gen_ = std::move(gen);
  gate_probs_ = at::Tensor();
  branches_.clear();
}

at::Tensor DecoderImpl::combine_heads(const at::Tensor& concat, at::Tensor& aux) {
  if (options_.combine == "dense") return multi_head_combine_(concat);
  if (options_.combine == "moe") return moe_combine_(concat, aux, gen_);
  // MVMoE-L: the dense/MoE gate comes from the mean attention output of the first decoder call
  // (over batch and POMO); every call then draws one branch for the whole batch, in training
  // and in evaluation alike, and scales the output by that branch's probability.
  if (!gate_probs_.defined()) gate_probs_ = torch::softmax(dense_or_moe(concat.mean(0).mean(0)) / 1.0, 0);
  at::Tensor branch;
  if (branches_.size() < forced_branches_.size()) {
    branch = torch::tensor({forced_branches_[branches_.size()]}, torch::kLong);
  } else {
    branch = torch::multinomial(gate_probs_, 1, false, gen_);
  }
  branches_.push_back(branch.item<int64_t>());
  const auto out = branches_.back() == 1 ? moe_combine_(concat, aux, gen_) : light_dense_(concat);
  return out * gate_probs_.index_select(0, branch);
}

at::Tensor DecoderImpl::forward(const at::Tensor& h_last, const at::Tensor& context, const at::Tensor& attend,
                                const at::Tensor& feasible, at::Tensor& aux) {
  const QueryParts parts = context_->query(h_last, context);
  const auto q = reshape_by_heads(parts.query, options_.heads);
  const auto attention = combine_heads(multi_head_attention(q, k_, v_, additive_mask(attend)), aux);
  auto state = context_->refine(attention);
  if (parts.residual.defined()) state = state + parts.residual;
  if (options_.idt) state = state + h_last + attr_mapping(context);
  if (options_.feed_forward) state = feed_forward(state) + state;
  const auto scores = torch::matmul(state, pointer_keys_) / std::sqrt(static_cast<double>(options_.embedding));
  const auto clipped = options_.logit_clipping * torch::tanh(scores);
  return torch::softmax(clipped + additive_mask(feasible), 2);
}

}  // namespace nco::model
