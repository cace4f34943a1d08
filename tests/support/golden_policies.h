// The two deterministic policies of the official-env golden checks (docs/PROTOCOLS.md §9).
#pragma once

#include <torch/types.h>

#include "envs/env.h"

namespace nco::test {

enum class Policy { MaxIndex, Nearest };

struct PolicyRun {
  int64_t steps = 0;        ///< env steps until every trajectory finished (the initial depot included)
  torch::Tensor cost;       ///< [B, P]
  torch::Tensor actions;    ///< [B, P, T]
};

/// maxidx: the highest-index feasible node. nearest: the nearest feasible customer (ties to the
/// lowest index), the depot only when no customer is feasible.
inline PolicyRun run_policy(const Instance& inst, Policy policy) {
  Env env(inst);
  const int64_t n1 = env.nodes();
  const auto index = torch::arange(n1, torch::kLong);
  const auto& locs = inst.locs;
  const auto dist = (locs.unsqueeze(2) - locs.unsqueeze(1)).norm(2, -1);  // [B, N+1, N+1]
  env.step(env.start_nodes());
  while (!env.done()) {
    const auto& feasible = env.feasible();
    torch::Tensor action;
    if (policy == Policy::MaxIndex) {
      action = torch::where(feasible, index, torch::full_like(index, -1)).argmax(2);
    } else {
      const auto rows = dist.gather(1, env.current_node().unsqueeze(2).expand({env.batch(), env.pomo(), n1}));
      auto score = rows.masked_fill(~feasible, INFINITY);
      score.select(2, 0).fill_(INFINITY);
      action = score.argmin(2);  // all-inf rows (no customer) give 0, the depot
    }
    env.step(action);
  }
  return {env.steps(), env.cost(), env.actions()};
}

}  // namespace nco::test
