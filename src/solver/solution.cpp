#include "solver/solution.h"

#include "core/error.h"
#include "solver/route_rules.h"

namespace nco::solver {

namespace {

bool has_delivery(const Problem& problem, const std::vector<int>& route) {
  for (const int c : route) {
    if (problem.demand[static_cast<std::size_t>(c)] > 0) return true;
  }
  return false;
}

}  // namespace

void Solution::reprice(const RouteRules& rules) {
  cost = 0.0;
  for (const auto& r : routes) cost += rules.route_cost(r.data(), static_cast<int>(r.size()));
}

std::vector<int> Solution::tour(const Problem& problem) const {
  std::vector<const std::vector<int>*> order;
  for (const auto& r : routes) {
    if (!r.empty() && (problem.protocol != Protocol::Mvmoe || has_delivery(problem, r))) order.push_back(&r);
  }
  if (problem.protocol == Protocol::Mvmoe) {
    for (const auto& r : routes) {
      if (!r.empty() && !has_delivery(problem, r)) order.push_back(&r);
    }
  }
  std::vector<int> out;
  for (const auto* r : order) {
    if (!out.empty()) out.push_back(0);
    out.insert(out.end(), r->begin(), r->end());
  }
  return out;
}

Solution Solution::from_tour(const Problem& problem, const std::vector<int>& tour) {
  Solution s;
  std::vector<int> route;
  for (const int node : tour) {
    if (node != 0) {
      route.push_back(node);
    } else if (!route.empty()) {
      s.routes.push_back(std::move(route));
      route.clear();
    }
  }
  if (!route.empty()) s.routes.push_back(std::move(route));
  s.reprice(RouteRules(problem));
  return s;
}

void require_servable(const Problem& problem) {
  const RouteRules rules(problem);
  for (int c = 1; c <= problem.n; ++c) {
    if (!rules.route_feasible(&c, 1)) {
      throw DataError(problem.label + ": customer " + std::to_string(c) +
                      " cannot be served: even a vehicle of its own (depot -> customer -> depot) breaks the " +
                      problem.variant.name() + " rules of the " + protocol_name(problem.protocol) +
                      " protocol, so the instance has no solution");
    }
  }
}

}  // namespace nco::solver
