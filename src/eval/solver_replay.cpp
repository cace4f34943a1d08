#include "eval/solver_replay.h"

namespace nco::train {

SolverReplay replay_solver_results(const Instance& instances, const InstanceSet& set,
                                   const std::vector<solver::SearchResult>& results, double cost_rounding_scale) {
  SolverReplay out;
  out.solutions.source = "the solver's tours for " + set.source;
  for (int64_t i = 0; i < set.num; ++i) {
    const auto& best = results[static_cast<std::size_t>(i)].best;
    const auto tour = best.tour(solver::Problem::from_set(set, i));
    out.solutions.tours.emplace_back(tour.begin(), tour.end());
    out.solutions.costs.push_back(best.cost);
  }
  CheckOptions check;
  check.cost_rounding_scale = cost_rounding_scale;
  for (const auto& r : check_solutions(instances, out.solutions, check)) {
    if (!r.feasible && !out.failure) out.failure = r;
    out.solutions.costs[static_cast<std::size_t>(r.index)] = r.cost;
  }
  return out;
}

}  // namespace nco::train
