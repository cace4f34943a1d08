// The light decoder: the encoder output H is projected once per batch into the glimpse keys and
// values (and, in RL4CO's layout, the pointer keys; the POMO family points at H itself); each
// step builds the query from h_C = [h_last, C_t] through the strategy's context module, attends
// over the nodes its mask allows, combines the heads (dense, MoE or MVMoE-L's dense/MoE choice),
// optionally applies ReLD's identity mapping and feed-forward, and scores every node:
// 10 tanh(q.k / sqrt(d)) under the feasibility mask, softmax.
//
// Two parameter layouts: the POMO family's (decoder.Wq_last, Wk, Wv, multi_head_combine; MTPOMO,
// MVMoE, ReLD, CaDA) and RL4CO's (decoder.context_embedding.project_context, pointer.project_out,
// project_node_embeddings = [glimpse K | glimpse V | pointer K], and the unused
// project_fixed_context RL4CO keeps; RouteFinder's models).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>

#include "envs/env.h"
#include "models/blocks.h"
#include "models/glimpse.h"
#include "models/moe.h"
#include "models/query.h"

namespace nco::model {

struct DecoderOptions {
  int64_t embedding = 128, heads = 8, context_width = 4;
  double logit_clipping = 10.0;
  std::string combine = "dense";  ///< dense | moe (MVMoE-4E) | light (MVMoE-4E-L)
  bool rl4co_layout = false;      ///< RL4CO's names, packed projections and projected pointer keys
  int64_t experts = 4, topk = 2;
  bool idt = false;               ///< ReLD: + h_last + W_idt C_t after the attention
  bool feed_forward = false;      ///< ReLD: x + FF(x) before the pointer
  int64_t ff_hidden = 512;
  QueryStrategy strategy;
  bool residual_before_projection = false;  ///< add the context module's residual before the combine
};

class DecoderImpl : public torch::nn::Module {
 public:
  explicit DecoderImpl(const DecoderOptions& o);

  /// Caches the glimpse keys/values and the pointer keys of H (B, N+1, d) for a batch.
  void set_kv(const at::Tensor& encoded);

  /// Factored decoding, from the next set_kv on: the linear maps of node embeddings leave the
  /// step loop. The query's map of h_last is applied to the N+1 node embeddings once per batch
  /// and gathered at each step (NodeSplitLinear); where the state the pointer scores with is the
  /// head combine's output itself (the original query: PRE and FGE on MTPOMO, POMO, RouteFinder,
  /// CaDA, and MVMoE), the combine W is folded into the pointer keys, K' = W^T K with the bias
  /// term b K, so that a step makes one product of the heads with K' instead of the combine and
  /// the pointer product; a MoE combine of linear experts folds each expert, and the gates weight
  /// the experts' scores (the official combine's replacement of exact zeros by eps, a measure-zero
  /// event, is then not made). Same math, float sums in another order (about 1e-7 relative: greedy
  /// tours and sampled draws may differ where two nodes' probabilities nearly tie); off, every
  /// step is the official code's operations bit for bit. Training turns it on by default
  /// (train.factored_decoding), evaluation does not (eval.factored_decoding).
  void set_factored(bool on);
  bool factored() const { return factored_; }
  /// The glimpse's and the pointer's arithmetic (glimpse.h): the official bits by default;
  /// DecoderArithmetic::Fast for eval.fast_attention, and in training (train.fast_attention) the
  /// glimpse's forward and backward. `fused_pointer_under_autograd`: with Fast, the pointer's too
  /// (train.fast_pointer).
  void set_arithmetic(DecoderArithmetic arithmetic, bool fused_pointer_under_autograd = false) {
    arithmetic_ = arithmetic;
    fused_pointer_under_autograd_ = fused_pointer_under_autograd;
  }
  DecoderArithmetic arithmetic() const { return arithmetic_; }
  /// Whether the current batch's head combine is folded into the pointer keys (factored, a dense
  /// combine or a MoE of linear experts, and a state that is the combine's output itself).
  bool folds_combine() const { return folded_keys_.defined(); }
  /// Starts a rollout: MVMoE-L draws its dense/MoE gate at the first decoder call of each.
  void begin_rollout(c10::optional<at::Generator> gen);

  /// Probabilities (B, P, N+1) of the next node. `attend` and `feasible` (B, P, N+1) bool;
  /// MoE losses are added to `aux`.
  at::Tensor forward(const at::Tensor& h_last, const at::Tensor& context, const at::Tensor& attend,
                     const at::Tensor& feasible, at::Tensor& aux);

  /// The next-node probabilities of `env`'s state: the query from the embedding of each
  /// trajectory's current node in `encoded` and the constraint variables `context` (B, P, m),
  /// attending over the nodes the strategy's mask allows. What every backbone's step is.
  at::Tensor next(const at::Tensor& encoded, const Env& env, const at::Tensor& context, at::Tensor& aux);

  const DecoderOptions& options() const { return options_; }

  /// MVMoE-L diagnostics and replay: the gate of the current rollout, the branches drawn so far
  /// (0 dense, 1 MoE), and optionally a branch sequence to follow instead of sampling.
  at::Tensor light_gate() const { return gate_probs_; }
  const std::vector<int64_t>& light_branches() const { return branches_; }
  void force_light_branches(std::vector<int64_t> branches) { forced_branches_ = std::move(branches); }

  /// MVMoE-L over the shards of one batch. The gate is the whole batch's: `batch_sum` turns this
  /// shard's sum over its instances of the first call's attention output (P, d) into the sum over
  /// the batch (detached; the shards meet there), divided by `batch_instances`; this shard's own
  /// part stays differentiable. Without gradients `whole_batch` may be set instead: it returns
  /// every shard's attention outputs in batch order, whose mean is then the unsharded one bit for
  /// bit. The branches are drawn from `branch_gen`, one stream every shard holds a copy of, so all
  /// draw the same. Unset: the rollout's batch and generator decide.
  struct LightGateSharing {
    std::function<at::Tensor(const at::Tensor& local_sum)> batch_sum;
    std::function<at::Tensor(const at::Tensor& local)> whole_batch;
    int64_t batch_instances = 0;
    at::Generator branch_gen;
  };
  void share_light_gate(std::optional<LightGateSharing> sharing) { light_sharing_ = std::move(sharing); }

  /// Test-time adaptation (EAS, search/eas.h), until the next set_kv: `adapter` maps the state
  /// embedding (B, P, d) just before the pointer (EAS-Lay's added layer), and `pointer_keys`
  /// (B, d', N+1) replaces the pointer keys of the current batch (EAS-Emb's embeddings). Either
  /// disables the folded combine, whose keys no longer describe the step. Empty / undefined: off.
  using StateAdapter = std::function<at::Tensor(const at::Tensor& state)>;
  void adapt(StateAdapter adapter, const at::Tensor& pointer_keys);
  /// Back to the batch's own decoder (the keys set_kv made).
  void clear_adaptation();
  bool adapted() const { return static_cast<bool>(adapter_) || adapted_keys_; }
  /// The pointer keys of the current batch (B, d', N+1): H^T for the POMO family, RL4CO's
  /// projected keys for RouteFinder's models.
  const at::Tensor& pointer_keys() const { return pointer_keys_; }

  /// Diagnostics: keep each step's raw pointer scores (B, P, N+1), q . k / sqrt(d) before the
  /// clipping and the mask (an extra product per step, so off by default).
  void record_logits(bool on) { record_logits_ = on; }
  const at::Tensor& last_logits() const { return last_logits_; }
  /// Analysis (nco-analyze): keep each step's state embedding (B, P, d), the vector the pointer
  /// scores the nodes with: the combined glimpse heads after the context module's refinement and
  /// residual (CARM), ReLD's identity mapping and feed-forward.
  void record_state(bool on) { record_state_ = on; }
  const at::Tensor& last_state() const { return last_state_; }

 private:
  at::Tensor combine_heads(const at::Tensor& concat, at::Tensor& aux);
  /// The step after the query: glimpse, combine, refinements, pointer. h_last may be undefined
  /// where nothing after the query reads it (factored decoding without ReLD's identity mapping).
  at::Tensor decode(const QueryParts& parts, const at::Tensor& h_last, const at::Tensor& context, const at::Tensor& attend,
                    const at::Tensor& feasible, at::Tensor& aux);
  void fold_combine_into_pointer_keys();
  /// The pointer over a folded MoE combine: the experts' scores weighted by the gates.
  at::Tensor mixture_pointer(const at::Tensor& heads, const NodeMask& mask, at::Tensor& aux);

  void register_combine(torch::nn::Module& owner);

  DecoderOptions options_;
  std::unique_ptr<ContextModule> context_;
  torch::nn::Linear Wk{nullptr}, Wv{nullptr}, project_node_embeddings{nullptr}, project_fixed_context{nullptr};
  torch::nn::Linear dense_combine_{nullptr};  // dense
  MoE moe_combine_{nullptr};                  // moe, or light's MoE branch
  torch::nn::Linear dense_or_moe{nullptr}, light_dense_{nullptr};
  torch::nn::Linear attr_mapping{nullptr};
  FeedForward feed_forward{nullptr};

  GlimpseKeys keys_;  ///< the glimpse's keys and values of the batch
  at::Tensor pointer_keys_;
  StateAdapter adapter_;
  bool adapted_keys_ = false;
  at::Tensor original_keys_;  ///< while the keys are adapted: set_kv's
  bool factored_ = false;
  DecoderArithmetic arithmetic_ = DecoderArithmetic::Official;
  bool fused_pointer_under_autograd_ = false;
  /// While folded: W^T K (B, d, N+1) and b K (B, 1, N+1); for a MoE, the E experts' side by side
  /// along the last axis, (B, d, E (N+1)) and (B, 1, E (N+1)).
  at::Tensor folded_keys_, folded_bias_;
  at::Tensor gate_probs_;
  bool record_logits_ = false, record_state_ = false;
  at::Tensor last_logits_, last_state_;
  c10::optional<at::Generator> gen_;
  std::vector<int64_t> branches_, forced_branches_;
  std::optional<LightGateSharing> light_sharing_;
};
TORCH_MODULE(Decoder);

}  // namespace nco::model
