// What the hybrid genetic search (hgs.h) works on: the instance seen as a capacitated VRP with a
// soft capacity (a route's excess load is paid for at a penalty per unit), and one individual —
// a giant tour, its routes, their cost and excess, and its place among the others (the
// broken-pairs distances behind the population's diversity).
#pragma once

#include <utility>
#include <vector>

#include "solver/problem.h"
#include "solver/route_rules.h"

namespace nco::solver {

/// The parameters of Vidal's HGS-CVRP (Computers & Operations Research 140, 2022), its defaults.
struct HgsParameters {
  int granular = 20;             ///< neighbours per customer the local search pairs it with
  int min_population = 25;       ///< mu: survivors of a selection
  int generation = 40;           ///< lambda: offspring added before a selection
  int elite = 4;                 ///< individuals whose fitness counts cost only
  int close = 5;                 ///< neighbours whose mean distance is an individual's diversity
  double target_feasible = 0.2;  ///< fraction of local-search outputs the penalty aims to keep feasible
  int restart_after = 20000;     ///< iterations without a new best before the population restarts
  int penalty_every = 100;       ///< iterations between penalty updates
};

/// The instance as HGS sees it: loads in double (fractions of the capacity), the legs the env
/// charges, each customer's granular neighbours, polar angles around the depot, and the judge.
class HgsData {
 public:
  HgsData(const Problem& problem, const HgsParameters& parameters);

  const Problem& problem;
  const HgsParameters parameters;
  const RouteRules rules;
  std::vector<double> demand;                   ///< [n+1] delivered fraction of the capacity
  std::vector<std::vector<int>> neighbours;     ///< [n+1] granular neighbours (symmetric relation)
  std::vector<double> angle;                    ///< [n+1] polar angle around the depot, radians
  double max_leg = 0.0, max_demand = 0.0;
  double min_demand = 1.0;  ///< smallest positive demand

  double leg(int a, int b) const { return static_cast<double>(problem.leg(a, b)); }
  /// A route's load beyond the capacity. Sums of float32 fractions of integer demands land within
  /// ~1e-7 of an exact fit, so 1e-6 of slack keeps exact fits exact; the judge has the last word.
  static double excess(double load) { return load > 1.0 + 1e-6 ? load - 1.0 : 0.0; }
  /// A route's excess for HGS: its excess load or, for a route within its slack that the judge
  /// still refuses (an exact fit under RouteFinder's strict float32 comparison), the smallest
  /// customer demand, as if over by one customer's worth.
  double route_excess(const std::vector<int>& route, double load) const;
  /// Whether HGS serves this instance: capacity the only constraint (no open routes, pickups,
  /// duration limit or time windows) and symmetric legs (its 2-opt moves reverse paths for free).
  static bool applies(const Problem& problem);
};

struct HgsIndividual {
  std::vector<int> giant;                   ///< every customer once, routes one after another
  std::vector<std::vector<int>> routes;     ///< non-empty routes
  double distance = 0.0;                    ///< what the env charges
  double excess = 0.0;                      ///< sum of the routes' excess loads
  double penalised = 0.0;                   ///< distance + penalty x excess
  bool feasible = false;                    ///< no excess: the judge allows every route
  std::vector<int> successor, predecessor;  ///< [n+1] per customer, 0 = the depot

  // Population bookkeeping: broken-pairs distances to the other members, nearest first.
  std::vector<std::pair<double, const HgsIndividual*>> proximity;
  double biased_fitness = 0.0;

  /// Sets cost, excess, feasibility and neighbours from `routes` (empty routes dropped).
  void evaluate(const HgsData& data, double penalty);
  /// Re-prices the excess at another penalty.
  void reprice(double penalty) { penalised = distance + penalty * excess; }
  /// The giant tour from the routes, taken in order of their barycentres' polar angles (so a
  /// crossover's slice of it keeps geographically close routes together).
  void giant_from_routes(const HgsData& data);
  /// Mean distance to the `count` nearest members of its subpopulation.
  double mean_distance_to_closest(int count) const;
};

/// Broken-pairs distance (Prins 2009, as Vidal's HGS uses it): the fraction of customers whose
/// neighbours in one solution are not their neighbours in the other.
double broken_pairs_distance(const HgsIndividual& a, const HgsIndividual& b, int customers);

}  // namespace nco::solver
