// Efficient active search (EAS; Hottung, Kwon & Tierney, ICLR 2022) over any constructive model
// of nco whose rows decode on their own. The trained weights stay frozen; a small set of new
// parameters per row (an instance under one augmentation) is trained on that row alone, by the
// POMO REINFORCE loss over sampled rollouts from every start plus lambda times an imitation loss
// that replays the best tour found so far (teacher forcing) and raises its probability.
//   EAS-Emb: the parameters are the node embeddings the pointer scores with (its keys), started at
//            the encoder's; the glimpse's keys and values stay the encoder's.
//   EAS-Lay: a residual layer on the state embedding just before the pointer,
//            s + relu(s W1 + b1) W2 + b2, W2 = b2 = 0 at the start (so the model's own policy).
// The search starts from the greedy POMO rollout (greedy x8 with augmentation), which is its
// first incumbent; each iteration then samples P tours per row and replays the incumbent.
// docs/SEARCH.md states where nco follows the published codes and where it differs.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <ATen/core/Tensor.h>

#include "envs/instance.h"
#include "models/model.h"
#include "models/policy.h"
#include "search/best_tours.h"
#include "search/search_outcome.h"

namespace nco::search {

enum class EasParameters { Embeddings, Layer };

struct EasOptions {
  EasParameters parameters = EasParameters::Layer;
  int64_t iterations = 200;        ///< sampled iterations after the greedy start (0: greedy alone)
  double seconds = 0.0;            ///< wall-clock budget of the whole batch, checked after each iteration (0: none)
  double learning_rate = 0.0041;   ///< Adam's, the published value for both variants
  double imitation_weight = 0.013; ///< lambda, the published value
  double weight_decay = 1e-6;      ///< Adam's L2 term, as the published EAS code sets it
  std::vector<uint64_t> row_seeds; ///< one per row of the batch (row_draws.h); empty: 0, 1, 2, ...
};

/// Throws ConfigError for settings EAS cannot run with, naming what is wrong.
void check_eas_options(const model::RoutingModelImpl& model, const EasOptions& options);

/// One EAS run, an iteration at a time (SGBS+EAS interleaves beam searches). The constructor
/// encodes the batch, makes the greedy POMO rollout, freezes the model's parameters and adds the
/// per-row ones; the destructor gives the model back as it was (parameters trainable as before,
/// decoder unadapted). The model's weights are never changed.
class EasRun {
 public:
  EasRun(model::RoutingModelImpl& model, const Instance& instance, const EasOptions& options,
         const model::RolloutOptions& rollout);
  ~EasRun();
  EasRun(const EasRun&) = delete;
  EasRun& operator=(const EasRun&) = delete;

  /// One iteration: P sampled tours per row and the incumbent's replay, every tour offered to
  /// best(), one Adam step on the per-row parameters.
  void iterate();
  /// Whether the iteration budget or the time budget is spent.
  bool spent() const;

  BestTours& best();
  const Env& started() const;                 ///< the state after the POMO starts (P trajectories)
  const at::Tensor& pomo_reward() const;      ///< [B, P] the last iteration's sampled rewards (greedy's before the first)
  SearchOutcome& outcome();                   ///< greedy_cost, decoder_calls, iterations so far

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// EAS on `instance` (every row searched on its own): the best tour found per row. `rollout`
/// gives the environment options and the decoder's arithmetic; decoding modes are EAS's own.
SearchOutcome eas(model::RoutingModelImpl& model, const Instance& instance, const EasOptions& options,
                  const model::RolloutOptions& rollout);

}  // namespace nco::search
