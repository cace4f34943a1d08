// Simulation-guided beam search (SGBS; Choo et al., NeurIPS 2022) over any constructive model of
// nco: a beam of width beta per (augmented) instance, started at the beta POMO starts whose
// greedy tours are best. At each step every beam node's gamma - 1 most probable children beyond
// the greedy one are expanded and each is completed greedily (the simulation); the beam keeps the
// beta children whose simulations are best, the beam nodes' own greedy children competing with
// the reward their last simulation gave them. docs/SEARCH.md describes it with the choices nco
// makes where the published algorithm is silent.
#pragma once

#include <cstdint>

#include <ATen/core/Tensor.h>

#include "envs/instance.h"
#include "models/model.h"
#include "models/policy.h"
#include "search/best_tours.h"
#include "search/search_outcome.h"

namespace nco::search {

struct SgbsOptions {
  int64_t beam = 4;       ///< beta: beam nodes per instance (at most the POMO size)
  int64_t expansion = 4;  ///< gamma: children considered per beam node (its greedy child included)
};

/// Runs SGBS on `instance` (every row searched on its own). `rollout` gives the environment
/// options (POMO size, cost rounding) and the decoder's arithmetic; its decode mode is ignored:
/// every simulation is greedy. Throws ConfigError for beta or gamma < 1, and for a model whose
/// decoding couples the rows of a batch (MVMoE-L).
SearchOutcome sgbs(model::RoutingModelImpl& model, const Instance& instance, const SgbsOptions& options,
                   const model::RolloutOptions& rollout);

/// Throws ConfigError for settings SGBS cannot run with (see sgbs()).
void check_sgbs_options(const model::RoutingModelImpl& model, const SgbsOptions& options);

/// The beam search alone, on the batch the model has begun: from `started` (the state after the
/// POMO starts, P trajectories), the beam begins at the beta starts whose `start_reward` [B, P]
/// is highest. Every tour it completes is offered to `best`; the final beam and the decoder calls
/// go to `out`. SGBS+EAS runs it with the decoder EAS adapted.
void beam_search(model::RoutingModelImpl& model, const Env& started, const at::Tensor& start_reward, const SgbsOptions& options,
                 BestTours& best, SearchOutcome& out);

}  // namespace nco::search
