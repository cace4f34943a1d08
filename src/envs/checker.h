// Replays given tours through the environment's own rules: per instance, whether every move was
// feasible (and if not, the first violated rule and where), whether the tour served everyone,
// and its cost under the protocol's cost function.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "envs/instance.h"
#include "problem/solutions.h"

namespace nco {

struct CheckRecord {
  int64_t index = 0;          ///< instance index within the checked set
  bool feasible = true;
  std::string rule;           ///< first violated rule: an env rule name, or "incomplete"
  int64_t step = -1;          ///< its position in the fed sequence [0, tour..., 0] (0 = the initial depot)
  int64_t node = -1;          ///< the node entered at that step
  int64_t prev_node = -1;
  double excess = 0.0;        ///< by how much (normalised units), where the rule measures it
  int64_t violations = 0;     ///< number of infeasible moves in the whole tour
  double cost = 0.0;          ///< tour length under the env's cost function
  double reference = 0.0;     ///< cost stored with the solution
};

struct CheckOptions {
  int64_t chunk = 1000;       ///< instances replayed together
  double cost_rounding_scale = 0.0;
};

/// One record per instance. Throws DataError if the counts differ or a tour names a node that
/// does not exist (a corrupt solution file, not an infeasible tour).
std::vector<CheckRecord> check_solutions(const Instance& instances, const SolutionSet& solutions,
                                         const CheckOptions& options = {});

}  // namespace nco
