// Rollouts of a routing model over the environment: greedy or sampled decoding from the POMO
// starts, or teacher forcing of given action sequences. Returns what training and evaluation
// need: actions, the probability of every chosen action, summed log-probabilities, tour costs
// and the MoE auxiliary loss.
#pragma once

#include <functional>
#include <memory>

#include <ATen/core/Generator.h>

#include "envs/env.h"
#include "models/glimpse.h"
#include "models/model.h"

namespace nco::model {

enum class Decode { Greedy, Sample };

struct RolloutOptions {
  Decode decode = Decode::Greedy;
  /// Sampling: draw from softmax(logits / T), i.e. the probabilities raised to 1/T and renormalised.
  double temperature = 1.0;
  EnvOptions env;                            ///< POMO size, cost rounding
  c10::optional<at::Generator> gen;          ///< sampling and the model's own draws
  /// Teacher forcing: (B, P, T) action sequences starting [0, start, ...] to replay instead of
  /// choosing; the rollout reports the model's probability of each. Undefined: decode.
  at::Tensor forced_actions;
  /// Greedy decoding: record, per trajectory, the smallest gap between the two most probable
  /// nodes over its steps (how close the decode came to a tie that round-off could flip).
  bool track_near_ties = false;
  /// Factored decoding (DecoderImpl::set_factored): the decoder's per-step linear maps of node
  /// embeddings computed once per batch. Off: the official code's operations, bit for bit.
  bool factored = false;
  /// The glimpse's and pointer's arithmetic (DecoderImpl::set_arithmetic).
  DecoderArithmetic arithmetic = DecoderArithmetic::Official;
  /// With Fast: the encoders' self-attention in the fused kernels under autograd too
  /// (train.fast_encoder; RoutingModelImpl::set_arithmetic).
  bool fast_encoder = false;
  /// With Fast: the decoder's pointer in the fused kernel under autograd too (train.fast_pointer).
  bool fast_pointer = false;
  /// Called at every decoding step with the state the model saw, its probabilities (B, P, N+1)
  /// and the chosen action (B, P), before the env moves: what analyses of the decoder read.
  std::function<void(const Env& env, const at::Tensor& probs, const at::Tensor& action)> observe;
};

struct Rollout {
  at::Tensor actions;       ///< (B, P, T) int64, starting with the depot
  at::Tensor chosen_prob;   ///< (B, P, T) probability of each action (1 for the forced ones)
  at::Tensor log_prob;      ///< (B, P) sum of log chosen_prob (differentiable in training)
  at::Tensor cost;          ///< (B, P) tour lengths
  at::Tensor aux_loss;      ///< 0-d MoE loss of the rollout
  int64_t steps = 0;        ///< env steps (the initial depot included)
  at::Tensor min_top2_gap;  ///< (B, P) with track_near_ties (greedy): min over steps of p(1st) - p(2nd)
};

/// Runs one rollout of `model` on `instance`. Throws Error if the episode does not end within
/// 2 (N+1) + 2 steps (a model or env bug, never an expected outcome).
Rollout rollout(RoutingModelImpl& model, const Instance& instance, const RolloutOptions& options = {});

/// A rollout advanced one decoding step at a time; rollout() is one run to its end. Shards of
/// one batch step in lockstep with it: a batch decodes until its last trajectory is done, its
/// finished rows choosing the depot (probability 1) meanwhile, so every shard must make as many
/// decoder calls as the longest one for the calls to line up (the MoE balance sums do).
class RolloutRun {
 public:
  /// Encodes the batch and takes the depot and the POMO start (or the forced first customer).
  RolloutRun(RoutingModelImpl& model, const Instance& instance, const RolloutOptions& options);
  RolloutRun(RolloutRun&&) noexcept;
  RolloutRun& operator=(RolloutRun&&) noexcept;
  ~RolloutRun();

  bool done() const;
  int64_t steps() const;  ///< env steps so far (the initial depot included)
  /// One decoding step, also once done (then every trajectory stays at the depot). Throws Error
  /// if the episode runs past its step limit unfinished.
  void step();
  /// The rollout so far.
  Rollout finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace nco::model
