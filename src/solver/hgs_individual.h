// What the hybrid genetic search (hgs.h) works on: the instance with soft capacities (mixed
// backhauls' load peak included), a soft length limit and soft time windows (a route's excess and
// time warp are paid for at a penalty per unit), the order of deliveries before pickups kept hard
// under B, and one individual — a giant tour, its routes, their cost and excess,
// and its place among the others (the broken-pairs distances behind the population's diversity).
#pragma once

#include <algorithm>
#include <limits>
#include <utility>
#include <vector>

#include "solver/problem.h"
#include "solver/route_rules.h"
#include "solver/route_segment.h"

namespace nco::solver {

/// The parameters of Vidal's HGS-CVRP (Computers & Operations Research 140, 2022), its defaults.
struct HgsParameters {
  int granular = 20;             ///< neighbours per customer the local search pairs it with
  int min_population = 25;       ///< mu: survivors of a selection
  int generation = 40;           ///< lambda: offspring added before a selection
  int elite = 4;                 ///< individuals whose fitness counts cost only
  int close = 5;                 ///< neighbours whose mean distance is an individual's diversity
  double target_feasible = 0.2;  ///< share of local-search outputs without excess load or length the load price aims at
  double target_punctual = 0.65; ///< share of local-search outputs without time warp the warp price aims at (hgs_population.cpp)
  int restart_after = 20000;     ///< iterations without a new best before the population restarts
  int penalty_every = 100;       ///< iterations between penalty updates
};

/// The prices of excess: per unit of excess load or length (`load`) and per unit of time warp
/// (`warp`), each adapted to its own share of feasible outputs. A single number sets both.
struct Penalty {
  double load = 1.0, warp = 1.0;
  Penalty() = default;
  Penalty(double both) : load(both), warp(both) {}  // NOLINT: a number prices both
  Penalty(double load_price, double warp_price) : load(load_price), warp(warp_price) {}
  Penalty operator*(double k) const { return {load * k, warp * k}; }
};

/// What a route carries and travels, in double: the delivered and collected totals (fractions of
/// the capacity) and its length (what HgsData::leg sums: no return leg when routes are open).
struct RouteLoad {
  double linehaul = 0.0, backhaul = 0.0;
  double length = 0.0;
  double warp = 0.0;  ///< time warp: the lateness the route's windows were forgiven (0 without TW)
  double peak = 0.0;  ///< mixed backhauls: the largest delivery plus what was collected before it (route_segment.h)
};

/// The instance as HGS sees it: loads in double (fractions of the capacity), the legs the env
/// charges, each customer's granular neighbours, polar angles around the depot, and the judge.
///
/// Beyond the CVRP it serves, under either protocol, open routes (the leg home costs nothing),
/// a route length limit and time windows and, under RouteFinder's rules, backhauls (B: a second
/// capacity for the collected load and no delivery after a pickup) and mixed backhauls (MB: any
/// order, each delivery within the capacity left beside what was collected before it, an excess
/// priced like the load's). The length excess is paid
/// per unit of the limit, so the load's price covers it in fractions of what is allowed; time warp
/// (Vidal et al. 2013) is paid per unit of time at a price of its own (Penalty), since a price
/// that suits the load does not suit the windows. The B order is not priced: every route HGS
/// builds keeps it (Split orders each route's deliveries first; the local search refuses moves
/// that break it). With windows, granular neighbours also weigh the windows' fit.
class HgsData {
 public:
  HgsData(const Problem& problem, const HgsParameters& parameters);

  const Problem& problem;
  const HgsParameters parameters;
  const RouteRules rules;
  std::vector<double> demand;                   ///< [n+1] delivered fraction of the capacity
  std::vector<double> pickup;                   ///< [n+1] collected fraction of the capacity (0 without B)
  std::vector<std::vector<int>> neighbours;     ///< [n+1] granular neighbours (symmetric relation)
  std::vector<double> angle;                    ///< [n+1] polar angle around the depot, radians
  double max_leg = 0.0, max_demand = 0.0;
  double min_demand = 1.0;  ///< smallest positive demand or pickup
  const bool open;          ///< routes end at their last customer
  const bool ordered;       ///< B under RouteFinder's rules: a route's deliveries before its pickups
  const bool mixed;         ///< MB: deliveries and pickups in any order, the load peak priced
  const bool has_limit;
  const double limit;       ///< the route length limit (+inf without L)
  const bool has_tw;
  /// Whether a route's excess depends on its order beyond its length (time windows, or the load
  /// peak of mixed backhauls): the local search then keeps and joins RouteSegment summaries.
  const bool sequenced;

  /// What a leg costs (the env's cost in double); nothing for the leg home of an open route.
  double leg(int a, int b) const { return cost_[static_cast<std::size_t>(a) * stride_ + static_cast<std::size_t>(b)]; }
  bool is_pickup(int c) const { return pickup[static_cast<std::size_t>(c)] > 0; }
  /// A route's load beyond the capacity. Sums of float32 fractions of integer demands land within
  /// ~1e-7 of an exact fit, so 1e-6 of slack keeps exact fits exact; the judge has the last word.
  static double excess(double load) { return load > 1.0 + 1e-6 ? load - 1.0 : 0.0; }
  /// A route's length beyond the limit, in units of the limit (the same relative slack).
  double length_excess(double length) const { return length > limit * (1.0 + 1e-6) ? (length - limit) / limit : 0.0; }
  /// Both capacities' excess, the load peak's and the length's (the time warp is priced apart).
  double excess(const RouteLoad& r) const {
    return excess(r.linehaul) + excess(r.backhaul) + excess(r.peak) + length_excess(r.length);
  }
  /// The load peak's excess of a route's customers (0 without mixed backhauls).
  double peak_excess(const RouteSegment& customers) const { return mixed ? excess(customers.peak) : 0.0; }
  /// The summary of visiting c alone (c = 0: the depot, open until the horizon; without windows
  /// every visit is open from 0 on and takes no time).
  RouteSegment visit(int c) const {
    const auto k = static_cast<std::size_t>(c);
    constexpr double kOpen = std::numeric_limits<double>::infinity();
    const double collect = mixed ? pickup[k] : 0.0, deliver = mixed && demand[k] > 0 ? demand[k] : -kOpen;
    if (!has_tw) return RouteSegment::visit(c, 0.0, kOpen, 0.0, collect, deliver);
    return RouteSegment::visit(c, window_start[k], window_end[k], service[k], collect, deliver);
  }
  /// `customers` (a summary of one or more visits) from the depot and, unless routes are open,
  /// back: the time warp of that route (Vidal et al. 2013: arriving after a window's end, the
  /// vehicle is taken back to that end and the lateness counted; it waits for a window's start,
  /// serves, and returns by the depot's end, or counts that lateness too).
  double warp_from_depot(const RouteSegment& customers) const {
    RouteSegment route = RouteSegment::join(visit(0), customers, travel(0, customers.first));
    if (!open) route = RouteSegment::join(route, visit(0), travel(customers.last, 0));
    return route.warp;
  }
  /// A route's customers joined in order into one summary (route must not be empty).
  RouteSegment segment_of(const std::vector<int>& route) const;
  /// A route's time warp, its visits joined in order (0 for no customers).
  double warp_of(const std::vector<int>& route) const;
  /// Travel time of a leg: its length (the env's float32 distance).
  double travel(int a, int b) const { return static_cast<double>(problem.d(a, b)); }
  std::vector<double> window_start, window_end, service;  ///< [n+1], empty without TW
  /// A route's totals and length, summed in route order.
  RouteLoad measure(const std::vector<int>& route) const;
  /// A route's excess for HGS: excess(load) or, for a route within its slack that the judge
  /// still refuses (an exact fit under RouteFinder's strict float32 comparisons), the smallest
  /// customer demand, as if over by one customer's worth.
  double route_excess(const std::vector<int>& route, const RouteLoad& load) const;
  /// Whether every pickup of a route comes after its last delivery.
  bool keeps_order(const std::vector<int>& route) const;
  /// Whether HGS serves this instance: backhauls only under RouteFinder's rules (B with every
  /// customer a delivery or a pickup, not both; MB with any), legs that cost
  /// their length where a limit applies, and symmetric legs (its 2-opt moves reverse paths between
  /// customers for free). `--method auto` runs HGS wherever this holds.
  static bool applies(const Problem& problem);

 private:
  // Every leg's cost, row-major: the local search reads little else, so one dense lookup.
  std::size_t stride_ = 0;
  std::vector<double> cost_;
};

struct HgsIndividual {
  std::vector<int> giant;                   ///< every customer once, routes one after another
  std::vector<std::vector<int>> routes;     ///< non-empty routes
  double distance = 0.0;                    ///< what the env charges
  double excess = 0.0;                      ///< sum of the routes' excesses (HgsData::route_excess)
  double warp = 0.0;                        ///< sum of the routes' time warp
  double penalised = 0.0;                   ///< distance + penalties x (excess, warp)
  bool feasible = false;                    ///< no excess: the judge allows every route
  std::vector<int> successor, predecessor;  ///< [n+1] per customer, 0 = the depot

  // Population bookkeeping: broken-pairs distances to the other members, nearest first.
  std::vector<std::pair<double, const HgsIndividual*>> proximity;
  double biased_fitness = 0.0;

  /// Sets cost, excess, feasibility and neighbours from `routes` (empty routes dropped).
  void evaluate(const HgsData& data, Penalty penalty);
  /// Re-prices the excess at another penalty.
  void reprice(Penalty penalty) { penalised = distance + penalty.load * excess + penalty.warp * warp; }
  /// The giant tour from the routes, taken in order of their barycentres' polar angles (so a
  /// crossover's slice of it keeps geographically close routes together).
  void giant_from_routes(const HgsData& data);
  /// Mean distance to the `count` nearest members of its subpopulation.
  double mean_distance_to_closest(int count) const;
};

/// The polar angle of a route's customers' mean direction from the depot (the order in which
/// giant tours and SREX take routes).
double route_angle(const HgsData& data, const std::vector<int>& route);

/// Broken-pairs distance (Prins 2009, as Vidal's HGS uses it): the fraction of customers whose
/// neighbours in one solution are not their neighbours in the other.
double broken_pairs_distance(const HgsIndividual& a, const HgsIndividual& b, int customers);

}  // namespace nco::solver
