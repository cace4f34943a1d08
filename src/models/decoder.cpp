#include "models/decoder.h"

#include <torch/types.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>

#include <cmath>

#include "core/error.h"
#include "models/batched_gemm.h"
#include "models/glimpse.h"
#include "models/mixture_pointer.h"

namespace nco::model {

DecoderImpl::DecoderImpl(const DecoderOptions& o) : options_(o) {
  const int64_t d = o.embedding;
  // Registration order = the official state-dict order of each layout.
  if (o.rl4co_layout) {
    auto context_embedding = register_module("context_embedding", std::make_shared<torch::nn::Module>("ContextEmbedding"));
    context_ = make_context_module(o.strategy.context, *context_embedding, d, o.context_width,
                                   QueryNames{"project_context", "project_context"});
    register_combine(*register_module("pointer", std::make_shared<torch::nn::Module>("PointerAttention")));
    project_node_embeddings = register_module("project_node_embeddings", linear_no_bias(d, 3 * d));
    project_fixed_context = register_module("project_fixed_context", linear_no_bias(d, d));  // unused, as in RL4CO
  } else {
    context_ = make_context_module(o.strategy.context, *this, d, o.context_width);
    Wk = register_module("Wk", linear_no_bias(d, d));
    Wv = register_module("Wv", linear_no_bias(d, d));
    register_combine(*this);
  }
  if (o.idt) attr_mapping = register_module("attr_mapping", linear_no_bias(o.context_width, d));
  if (o.feed_forward) feed_forward = register_module("feed_forward", FeedForward(d, o.ff_hidden));
}

void DecoderImpl::register_combine(torch::nn::Module& owner) {
  const int64_t d = options_.embedding;
  const bool rl4co = options_.rl4co_layout;
  // POMO family: multi_head_combine (with bias), MVMoE-L's _moe/_dense pair. RL4CO: project_out
  // (bias-free), MVMoE-L's project_out/project_out_dense pair.
  const std::string dense = rl4co ? "project_out" : "multi_head_combine";
  auto dense_layer = [&] { return rl4co ? linear_no_bias(d, d) : torch::nn::Linear(d, d); };
  const MoEOptions moe{d, d, options_.experts, options_.topk, 0, false};
  if (options_.combine == "dense") {
    dense_combine_ = owner.register_module(dense, dense_layer());
  } else if (options_.combine == "moe") {
    moe_combine_ = owner.register_module(dense, MoE(moe));
  } else if (options_.combine == "light") {
    dense_or_moe = owner.register_module("dense_or_moe", linear_no_bias(d, 2));
    moe_combine_ = owner.register_module(rl4co ? "project_out" : "multi_head_combine_moe", MoE(moe));
    light_dense_ = owner.register_module(rl4co ? "project_out_dense" : "multi_head_combine_dense", dense_layer());
  } else {
    throw ConfigError("unknown decoder combine '" + options_.combine + "': expected dense, moe or light");
  }
}

void DecoderImpl::set_kv(const at::Tensor& encoded) {
  adapter_ = nullptr;
  adapted_keys_ = false;
  original_keys_ = at::Tensor();
  // A training rollout under the fast arithmetic runs the fused glimpse backward at every step:
  // its operands laid out once here.
  const bool fused_backward = arithmetic_ == DecoderArithmetic::Fast && at::GradMode::is_enabled();
  if (options_.rl4co_layout) {
    const auto parts = project_node_embeddings(encoded).chunk(3, -1);
    keys_ = prepare_glimpse_keys(reshape_by_heads(parts[0], options_.heads), reshape_by_heads(parts[1], options_.heads),
                                 fused_backward);
    pointer_keys_ = parts[2].transpose(1, 2);
  } else {
    keys_ = prepare_glimpse_keys(reshape_by_heads(Wk(encoded), options_.heads), reshape_by_heads(Wv(encoded), options_.heads),
                                 fused_backward);
    pointer_keys_ = encoded.transpose(1, 2);
  }
  // The fast pointer reads its keys along the nodes: laid out so once per batch, not per step.
  if (arithmetic_ == DecoderArithmetic::Fast) pointer_keys_ = pointer_keys_.contiguous();
  context_->prepare_nodes(factored_ ? encoded : at::Tensor());
  fold_combine_into_pointer_keys();
}

void DecoderImpl::adapt(StateAdapter adapter, const at::Tensor& pointer_keys) {
  adapter_ = std::move(adapter);
  if (pointer_keys.defined()) {
    if (pointer_keys.sizes() != pointer_keys_.sizes()) {
      throw Error("decoder: adapted pointer keys of shape " + c10::str(pointer_keys.sizes()) + " for keys of shape " +
                  c10::str(pointer_keys_.sizes()));
    }
    if (!adapted_keys_) original_keys_ = pointer_keys_;
    pointer_keys_ = pointer_keys;
    adapted_keys_ = true;
  }
  if (adapted()) folded_keys_ = folded_bias_ = at::Tensor();
}

void DecoderImpl::clear_adaptation() {
  adapter_ = nullptr;
  if (adapted_keys_) pointer_keys_ = original_keys_;
  adapted_keys_ = false;
  original_keys_ = at::Tensor();
  fold_combine_into_pointer_keys();
}

void DecoderImpl::set_factored(bool on) {
  factored_ = on;
  context_->prepare_nodes(at::Tensor());
  folded_keys_ = folded_bias_ = at::Tensor();
}

void DecoderImpl::fold_combine_into_pointer_keys() {
  folded_keys_ = folded_bias_ = at::Tensor();
  const bool state_is_combine = !options_.idt && !options_.feed_forward && context_->passes_attention_through();
  if (!factored_ || !state_is_combine) return;
  // Dense: state K = (heads W^T + b) K = heads (W^T K) + b K. A MoE of linear experts (MVMoE's):
  // state = sum_e g_e (heads W_e^T + b_e), so each expert's W_e^T K and b_e K, side by side along
  // the last axis, and the gates weight the experts' scores (mixture_pointer).
  std::vector<torch::nn::LinearImpl*> maps;
  if (options_.combine == "dense") maps.push_back(dense_combine_.get());
  if (options_.combine == "moe" && moe_combine_->linear_expert(0) != nullptr) {
    for (int64_t e = 0; e < moe_combine_->experts_count(); ++e) maps.push_back(moe_combine_->linear_expert(e));
  }
  if (maps.empty()) return;
  std::vector<at::Tensor> keys, biases;
  for (auto* map : maps) {
    keys.push_back(torch::matmul(map->weight.t(), pointer_keys_));
    if (map->bias.defined()) biases.push_back(torch::matmul(map->bias, pointer_keys_).unsqueeze(1));
  }
  folded_keys_ = keys.size() == 1 ? keys[0] : torch::cat(keys, 2);
  if (!biases.empty()) folded_bias_ = biases.size() == 1 ? biases[0] : torch::cat(biases, 2);
}

at::Tensor DecoderImpl::mixture_pointer(const at::Tensor& heads, const NodeMask& mask, at::Tensor& aux) {
  const int64_t b = heads.size(0), p = heads.size(1), d = heads.size(2);
  const int64_t experts = moe_combine_->experts_count();
  // The gates the MoE combine would weight its experts' outputs with, its balance terms recorded.
  const auto gates = moe_combine_->route(heads.reshape({b * p, d}), aux, gen_).view({b, p, experts});
  auto per_expert = tracked_batched_matmul(heads, folded_keys_);
  if (folded_bias_.defined()) per_expert = per_expert + folded_bias_;
  return mixture_pointer_probs(per_expert, gates, mask, options_.logit_clipping, d, options_.topk);
}

void DecoderImpl::begin_rollout(c10::optional<at::Generator> gen) {
  gen_ = std::move(gen);
  gate_probs_ = at::Tensor();
  branches_.clear();
}

at::Tensor DecoderImpl::combine_heads(const at::Tensor& concat, at::Tensor& aux) {
  if (options_.combine == "dense") return dense_combine_(concat);
  if (options_.combine == "moe") return moe_combine_(concat, aux, gen_);
  // MVMoE-L: the dense/MoE gate comes from the mean attention output of the first decoder call
  // (over batch and POMO); every call then draws one branch for the whole batch, in training
  // and in evaluation alike, and scales the output by that branch's probability.
  if (!gate_probs_.defined()) {
    at::Tensor batch_mean;
    if (light_sharing_ && light_sharing_->whole_batch) {
      batch_mean = light_sharing_->whole_batch(concat).mean(0);
    } else if (light_sharing_) {
      // The batch's mean, with this shard's own part left differentiable: its value is the same
      // on every shard (the added difference is exactly zero), so every shard draws alike.
      const auto local = concat.sum(0);
      const auto n = static_cast<double>(light_sharing_->batch_instances);
      batch_mean = light_sharing_->batch_sum(local.detach()) / n + (local - local.detach()) / n;
    } else {
      batch_mean = concat.mean(0);
    }
    gate_probs_ = torch::softmax(dense_or_moe(batch_mean.mean(0)) / 1.0, 0);
  }
  at::Tensor branch;
  if (branches_.size() < forced_branches_.size()) {
    branch = torch::tensor({forced_branches_[branches_.size()]}, torch::kLong);
  } else {
    branch = torch::multinomial(gate_probs_, 1, false, light_sharing_ ? c10::optional<at::Generator>(light_sharing_->branch_gen) : gen_);
  }
  branches_.push_back(branch.item<int64_t>());
  const auto out = branches_.back() == 1 ? moe_combine_(concat, aux, gen_) : light_dense_(concat);
  return out * gate_probs_.index_select(0, branch);
}

at::Tensor DecoderImpl::next(const at::Tensor& encoded, const Env& env, const at::Tensor& context, at::Tensor& aux) {
  const auto& attend = options_.strategy.mask == AttentionMask::Unvisited ? env.unvisited() : env.feasible();
  const auto& nodes = env.current_node();
  if (!factored_) {
    const auto h_last = embeddings_at(encoded, nodes);
    return decode(context_->query(h_last, context), h_last, context, attend, env.feasible(), aux);
  }
  const auto h_last = options_.idt ? embeddings_at(encoded, nodes) : at::Tensor();
  return decode(context_->query_at(encoded, nodes, context), h_last, context, attend, env.feasible(), aux);
}

at::Tensor DecoderImpl::forward(const at::Tensor& h_last, const at::Tensor& context, const at::Tensor& attend,
                                const at::Tensor& feasible, at::Tensor& aux) {
  return decode(context_->query(h_last, context), h_last, context, attend, feasible, aux);
}

at::Tensor DecoderImpl::decode(const QueryParts& parts, const at::Tensor& h_last, const at::Tensor& context,
                               const at::Tensor& attend, const at::Tensor& feasible, at::Tensor& aux) {
  const auto q = reshape_by_heads(parts.query, options_.heads);
  // One float form per mask and step, shared by the glimpse and the pointer (PRE attends over the
  // feasible nodes themselves). CaDA's official glimpse adds the boolean mask to the scores
  // instead: +1 on feasible nodes, none hidden.
  const NodeMask probability_mask = NodeMask::of(feasible);
  const NodeMask glimpse_mask = options_.strategy.mask == AttentionMask::FeasibleBias ? NodeMask::of(attend.to(torch::kFloat32))
                                : attend.is_same(feasible)                          ? probability_mask
                                                                                    : NodeMask::of(attend);
  auto heads = glimpse(q, keys_, glimpse_mask, arithmetic_);
  if (folded_keys_.defined() && !record_state_ && !record_logits_) {
    if (options_.combine == "moe") return mixture_pointer(heads, probability_mask, aux);
    return pointer_probs(heads, folded_keys_, probability_mask, options_.logit_clipping, folded_bias_, arithmetic_,
                         fused_pointer_under_autograd_);
  }
  const bool early = parts.residual.defined() && options_.residual_before_projection;
  if (early) heads = heads + parts.residual;
  auto state = context_->refine(combine_heads(heads, aux));
  if (parts.residual.defined() && !early) state = state + parts.residual;
  if (options_.idt) state = state + h_last + attr_mapping(context);
  if (options_.feed_forward) state = feed_forward(state) + state;
  if (adapter_) state = adapter_(state);
  if (record_state_) last_state_ = state.detach();
  if (record_logits_) last_logits_ = pointer_scores(state, pointer_keys_).detach();
  return pointer_probs(state, pointer_keys_, probability_mask, options_.logit_clipping, {}, arithmetic_,
                       fused_pointer_under_autograd_);
}

}  // namespace nco::model
