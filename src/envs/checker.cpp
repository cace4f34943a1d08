#include "envs/checker.h"

#include <torch/types.h>

#include "core/error.h"
#include "envs/env.h"

namespace nco {

namespace {

// The fed sequence per instance: its tour, then the closing return to the depot, padded with
// 0 to the longest; `fed_length` counts the tour plus that return.
struct FedTours {
  torch::Tensor actions;  // [B, longest] int64
  std::vector<int64_t> fed_length;
};

FedTours fed_tours(const SolutionSet& sols, int64_t first, int64_t b, int64_t n) {
  FedTours fed;
  fed.fed_length.resize(static_cast<std::size_t>(b));
  int64_t longest = 0;
  for (int64_t i = 0; i < b; ++i) {
    const auto& tour = sols.tours[static_cast<std::size_t>(first + i)];
    for (std::size_t k = 0; k < tour.size(); ++k) {
      if (tour[k] < 0 || tour[k] > n) {
        throw DataError(sols.source + ": solution " + std::to_string(first + i) + ": node " + std::to_string(tour[k]) +
                        " at position " + std::to_string(k) + " does not exist (customers are 1.." + std::to_string(n) + ")");
      }
    }
    fed.fed_length[static_cast<std::size_t>(i)] = static_cast<int64_t>(tour.size()) + 1;
    longest = std::max(longest, fed.fed_length[static_cast<std::size_t>(i)]);
  }
  fed.actions = torch::zeros({b, longest}, torch::kLong);
  auto* p = fed.actions.data_ptr<int64_t>();
  for (int64_t i = 0; i < b; ++i) {
    const auto& tour = sols.tours[static_cast<std::size_t>(first + i)];
    std::copy(tour.begin(), tour.end(), p + i * longest);
  }
  return fed;
}

// Records, on the instances that first break a rule at step t, which node broke which rules
// (all rules that block it, joined by '+'; the excess is the first rule's).
void record_violations(Env& env, const torch::Tensor& action, const torch::Tensor& violating, int64_t t,
                       std::vector<CheckRecord>& records) {
  const int64_t b = action.size(0);
  const auto terms = env.explain();
  const auto rows = violating.nonzero().view({-1});
  const auto prev = env.current_node().view({b});
  for (int64_t k = 0; k < rows.size(0); ++k) {
    const int64_t i = rows[k].item<int64_t>();
    const int64_t node = action[i][0].item<int64_t>();
    CheckRecord& r = records[static_cast<std::size_t>(i)];
    ++r.violations;
    if (!r.feasible) continue;
    r.feasible = false;
    r.step = t + 1;
    r.node = node;
    r.prev_node = prev[i].item<int64_t>();
    for (const auto& term : terms) {
      if (!term.blocked[i][0][node].item<bool>()) continue;
      if (r.rule.empty()) {
        r.rule = term.rule;
        if (term.excess.defined()) r.excess = term.excess[i][0][node].item<double>();
      } else {
        r.rule += "+" + term.rule;
      }
    }
    if (r.rule.empty()) r.rule = "infeasible";
  }
}

void check_chunk(const Instance& inst, const SolutionSet& sols, int64_t first, const CheckOptions& options,
                 std::vector<CheckRecord>& out) {
  const int64_t b = inst.batch();
  const FedTours fed = fed_tours(sols, first, b, inst.size());
  const int64_t longest = fed.actions.size(1);
  std::vector<int64_t> len(fed.fed_length);
  const auto active_until = torch::from_blob(len.data(), {b}, torch::kLong).clone();

  EnvOptions env_options;
  env_options.multi_start = false;
  env_options.pomo_size = 1;
  env_options.cost_rounding_scale = options.cost_rounding_scale;
  Env env(inst, env_options);

  std::vector<CheckRecord> records(static_cast<std::size_t>(b));
  for (int64_t i = 0; i < b; ++i) {
    records[static_cast<std::size_t>(i)].index = first + i;
    records[static_cast<std::size_t>(i)].reference = sols.costs[static_cast<std::size_t>(first + i)];
  }
  for (int64_t t = 0; t < longest; ++t) {
    const auto action = fed.actions.slice(1, t, t + 1).contiguous();  // [B, 1]
    const auto allowed = env.feasible().gather(2, action.unsqueeze(2)).view({b});
    const auto violating = ~allowed & (active_until > t);
    if (violating.any().item<bool>()) record_violations(env, action, violating, t, records);
    env.step(action);
  }
  const auto finished = env.finished().view({b});
  const auto cost = env.cost().view({b}).to(torch::kFloat64);
  for (int64_t i = 0; i < b; ++i) {
    CheckRecord& r = records[static_cast<std::size_t>(i)];
    r.cost = cost[i].item<double>();
    if (!finished[i].item<bool>() && r.feasible) {
      r.feasible = false;
      r.rule = "incomplete";
      r.step = fed.fed_length[static_cast<std::size_t>(i)];
    }
    out.push_back(r);
  }
}

}  // namespace

std::vector<CheckRecord> check_solutions(const Instance& instances, const SolutionSet& solutions,
                                         const CheckOptions& options) {
  if (instances.batch() != solutions.num()) {
    throw DataError(solutions.source + ": " + std::to_string(solutions.num()) + " solutions for " +
                    std::to_string(instances.batch()) + " instances of " + instances.source);
  }
  std::vector<CheckRecord> out;
  out.reserve(static_cast<std::size_t>(instances.batch()));
  const int64_t chunk = std::max<int64_t>(1, options.chunk);
  for (int64_t first = 0; first < instances.batch(); first += chunk) {
    const int64_t last = std::min(instances.batch(), first + chunk);
    check_chunk(instances.slice(first, last), solutions, first, options, out);
  }
  return out;
}

}  // namespace nco
