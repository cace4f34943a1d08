// The classical solver's results in the env's tour encoding, replayed through the env, which is the
// judge of record: the solver's own judge gives the same verdicts (a unit test holds it to that);
// this is where a difference would surface, before any tour is written or scored.
#pragma once

#include <optional>
#include <vector>

#include "envs/checker.h"
#include "envs/instance.h"
#include "solver/search.h"

namespace nco::train {

struct SolverReplay {
  SolutionSet solutions;               ///< one tour per instance; costs are the env's, in its units
  std::optional<CheckRecord> failure;  ///< the first tour the env refuses, if any
};

/// `results[i]` solves instance i of `set`, whose batch is `instances`; legs are costed with
/// `cost_rounding_scale` as the env does (0: unrounded).
SolverReplay replay_solver_results(const Instance& instances, const InstanceSet& set,
                                   const std::vector<solver::SearchResult>& results, double cost_rounding_scale);

}  // namespace nco::train
