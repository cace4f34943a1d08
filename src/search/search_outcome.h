// What every test-time search of nco returns (search/sgbs.h, search/eas.h).
#pragma once

#include <cstdint>

#include <ATen/core/Tensor.h>

namespace nco::search {

/// The best tour a search found for each row of its (augmented) batch.
struct SearchOutcome {
  at::Tensor cost;         ///< [B] f32 env cost of the best tour found
  at::Tensor actions;      ///< [B, L] int64 its actions, depot first, zero-padded to L = 2 (N+1) + 4
  at::Tensor greedy_cost;  ///< [B] f32 the greedy POMO rollout's best over its starts (where the search starts)
  at::Tensor final_cost;   ///< [B] f32 SGBS: the best tour of the (last) final beam, the published answer; EAS: undefined
  at::Tensor final_beam_cost;     ///< [B, beta] f32 SGBS: every final beam node's tour cost
  at::Tensor final_beam_actions;  ///< [B, beta, T] int64 their actions
  int64_t decoder_calls = 0;  ///< model.next_probs calls (each over a whole batch of trajectories)
  int64_t iterations = 0;     ///< EAS iterations (SGBS+EAS: loops) made; 0 for SGBS
};

}  // namespace nco::search
