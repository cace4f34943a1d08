// A solution as a set of routes, and its conversion to and from the env's tour encoding
// (customers, a single 0 between routes, no leading or trailing 0).
#pragma once

#include <vector>

#include "solver/problem.h"
#include "solver/route_rules.h"

namespace nco::solver {

struct Solution {
  std::vector<std::vector<int>> routes;  ///< customers of each route, depot implied at both ends
  double cost = 0.0;                     ///< sum of RouteRules::route_cost

  /// Sets `cost` from the routes.
  void reprice(const RouteRules& rules);

  /// The env encoding. Under MVMoE, routes with a delivery come first: a vehicle leaves the
  /// depot empty for a pickup-only route only once no delivery is left.
  std::vector<int> tour(const Problem& problem) const;
  /// Splits a tour at its depot visits (empty routes dropped) and prices it. Does not judge it.
  static Solution from_tour(const Problem& problem, const std::vector<int>& tour);
};

/// Throws DataError naming the instance and the customer if some customer cannot be served even
/// by a vehicle of its own (depot -> customer -> depot), i.e. the instance has no solution.
void require_servable(const Problem& problem);

}  // namespace nco::solver
