#pragma once

#include <torch/types.h>

#include <cmath>
#include <string>
#include <vector>

#include "envs/env.h"

namespace nco::test {

/// Moves trajectory (0, 0) of a single-trajectory env to `node`.
inline void go(Env& env, int64_t node) { env.step(torch::full({env.batch(), env.pomo()}, node, torch::kLong)); }

/// The feasible row of trajectory (b, p) as a vector of 0/1.
inline std::vector<int> feasible_row(const Env& env, int64_t b = 0, int64_t p = 0) {
  const auto row = env.feasible()[b][p].to(torch::kInt32).contiguous();
  return std::vector<int>(row.data_ptr<int>(), row.data_ptr<int>() + row.numel());
}

inline std::vector<int> unvisited_row(const Env& env, int64_t b = 0, int64_t p = 0) {
  const auto row = env.unvisited()[b][p].to(torch::kInt32).contiguous();
  return std::vector<int>(row.data_ptr<int>(), row.data_ptr<int>() + row.numel());
}

/// The rules that block `node` for trajectory (b, p), joined with '+'.
inline std::string blocked_by(const Env& env, int64_t node, int64_t b = 0, int64_t p = 0) {
  std::string out;
  for (const auto& t : env.explain()) {
    if (t.blocked[b][p][node].item<bool>()) out += (out.empty() ? "" : "+") + t.rule;
  }
  return out;
}

inline std::vector<float> context_row(const Env& env, ContextLayout layout, int64_t b = 0, int64_t p = 0) {
  const auto row = env.context(layout)[b][p].contiguous();
  return std::vector<float>(row.data_ptr<float>(), row.data_ptr<float>() + row.numel());
}

/// Element-wise equality up to float32 rounding of hand-computed values.
inline bool close_to(const std::vector<float>& got, const std::vector<float>& want, float tol = 1e-5f) {
  if (got.size() != want.size()) return false;
  for (std::size_t i = 0; i < got.size(); ++i) {
    if (std::abs(got[i] - want[i]) > tol) return false;
  }
  return true;
}

}  // namespace nco::test
