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

namespace nco::search {

struct SgbsOptions {
  int64_t beam = 4;       ///< beta: beam nodes per instance (at most the POMO size)
  int64_t expansion = 4;  ///< gamma: children considered per beam node (its greedy child included)
};

/// The best tour a search found for each row of its (augmented) batch.
struct SearchOutcome {
  at::Tensor cost;         ///< [B] f32 env cost of the best tour found
  at::Tensor actions;      ///< [B, L] int64 its actions, depot first, zero-padded to L = 2 (N+1) + 4
  at::Tensor greedy_cost;  ///< [B] f32 the greedy POMO rollout's best over its starts (where the search starts)
  at::Tensor final_cost;   ///< [B] f32 the best tour of the final beam (the published algorithm's answer)
  at::Tensor final_beam_cost;     ///< [B, beta] f32 every final beam node's tour cost
  at::Tensor final_beam_actions;  ///< [B, beta, T] int64 their actions
  int64_t decoder_calls = 0;  ///< model.next_probs calls (each over a whole batch of trajectories)
};

/// Runs SGBS on `instance` (every row searched on its own). `rollout` gives the environment
/// options (POMO size, cost rounding) and the decoder's arithmetic; its decode mode is ignored:
/// every simulation is greedy. Throws ConfigError for beta or gamma < 1, and for a model whose
/// decoding couples the rows of a batch (MVMoE-L).
SearchOutcome sgbs(model::RoutingModelImpl& model, const Instance& instance, const SgbsOptions& options,
                   const model::RolloutOptions& rollout);

}  // namespace nco::search
