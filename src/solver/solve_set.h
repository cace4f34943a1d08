// Solving many instances: one search per instance on a pool of worker threads. Each instance's
// seed is the base seed plus its index in the file, so results do not depend on the number of
// workers, nor on which slice of the file a run covers.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "problem/instance_set.h"
#include "solver/search.h"

namespace nco::solver {

struct SetSearch {
  SearchOptions options;                ///< options.seed is the base seed
  int jobs = 1;                         ///< worker threads
  int64_t first_index = 0;              ///< index of set's first instance in its file (the seed offset)
  double cost_rounding_scale = 0.0;     ///< > 0: legs cost as the env rounds them (Problem::from_set)
  /// Called after each instance (from the finishing worker, serialised): done count, result.
  std::function<void(int64_t done, int64_t index, const SearchResult& result)> on_solved;
};

/// Solves every instance of `set`; `initial` (empty, or one tour per instance in the env
/// encoding) gives starting solutions. Errors of any instance are rethrown after all workers stop.
std::vector<SearchResult> solve_set(const InstanceSet& set, const SetSearch& how,
                                    const std::vector<std::vector<int>>& initial = {});

}  // namespace nco::solver
