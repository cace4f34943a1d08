// The solver's one feasibility judge: the environment's step rules (envs/rules_mvmoe.cpp,
// envs/rules_routefinder.cpp) for a single vehicle, in scalar float32 with the env's operation
// order, so a move the judge allows is a move the env allows.
//
// The two protocols differ in more than constants:
//  * MVMoE: one signed "load" counter starts at 1 and drops by the signed demand (a pickup, with
//    negative demand, raises it); a delivery needs load + 1e-5 >= demand, a pickup must leave
//    load - demand <= 1 + 1e-5, so a vehicle leaving with deliveries can pick up no more than it
//    has delivered. Once no delivery is left anywhere, the vehicle leaves the depot with load 0
//    and only collects. Every comparison has the 1e-5 tolerance; open routes skip the depot tests.
//  * RouteFinder: separate delivery and pickup counters, both at most 1, no tolerance, strict
//    time-window comparisons; under B no delivery may follow a pickup, under MB a delivery must
//    also fit beside the pickups on board.
#pragma once

#include <vector>

#include "solver/problem.h"

namespace nco::solver {

/// What RouteRules::surely_allows needs of a feasible route, kept per route by the search.
struct RouteSummary {
  double linehaul = 0.0, backhaul = 0.0;  ///< delivered and collected totals, in double
  double length = 0.0;   ///< the rules' length (Problem::d, summed in double; no return leg when open)
  int first_pickup = 0;  ///< index of its first pickup customer (its size if none)
  int last_delivery = -1;  ///< index of its last delivery customer (-1 if none)
};

/// A vehicle's state after its last move.
struct VehicleState {
  int current = 0;
  float load = 1.0f;           ///< MVMoE's signed counter
  float used_linehaul = 0.0f;  ///< RouteFinder's delivered amount on this route
  float used_backhaul = 0.0f;  ///< RouteFinder's collected amount on this route
  float length = 0.0f;         ///< distance travelled on this route
  float time = 0.0f;           ///< time after service at `current`
};

class RouteRules {
 public:
  explicit RouteRules(const Problem& problem);

  /// A vehicle at the depot. MVMoE: `deliveries_left` says whether any delivery customer is
  /// still unserved in the whole tour (if none, it leaves empty for pickups only).
  VehicleState at_depot(bool deliveries_left) const;

  /// Whether the env allows moving from `s.current` to customer `node` (1..n). `node` must be
  /// unvisited; the caller tracks visits. (RouteFinder's B rule also asks that some delivery be
  /// left unserved, which holds whenever `node` itself is an unserved delivery.)
  bool can_visit(const VehicleState& s, int node) const;
  /// Moves the vehicle to customer `node`.
  void visit(VehicleState& s, int node) const;
  /// Whether the vehicle may go back to the depot from its current customer.
  bool can_return(const VehicleState& s) const;

  /// A whole route (customers in order, depot at both ends implied) from a fresh vehicle.
  /// MVMoE: a route with no delivery leaves with load 0, which the env allows only after the
  /// last delivery route (`Solution::tour` orders routes so).
  bool route_feasible(const int* customers, int count) const;
  /// The position of the first customer of a route (from a fresh vehicle) that the rules do not
  /// allow, `count - 1` if only the return fails, or -1 if the route is feasible.
  int first_violation(const int* customers, int count) const;
  /// Continues a route from `s`, visiting `count` more customers and returning.
  bool continue_feasible(VehicleState s, const int* customers, int count) const;

  /// With time windows, a necessary condition for inserting before a customer without walking the
  /// rest of the route: `latest[k]` (k < count) is, in double, the latest arrival at customers[k]
  /// (before waiting for its window) from which the rest of the route can still keep every window
  /// and the return, -inf where no arrival can. Loads and the duration limit are not in it. The
  /// judge's float32 times differ from these doubles by far less than lateness_margin(), so an
  /// arrival later than latest[k] + lateness_margin() always fails the judge.
  void latest_arrivals(const int* customers, int count, std::vector<double>& latest) const;
  /// 1e-3 of the depot's closing time (at least 1e-3): a route's times sum a few hundred float32
  /// roundings of 6e-8 relative each.
  double lateness_margin() const;

  /// The totals, length and delivery / pickup order of a route (customers in order).
  RouteSummary summarize(const int* customers, int count) const;
  /// A sufficient condition, without walking the route, for the judge to allow customer `c` at
  /// position `pos` (before customers[pos]) of a feasible route, `added_length` being what the
  /// insertion adds to its length (Problem::d; no return leg when open): RouteFinder's rules
  /// without time windows and without mixed backhauls, on an instance where every customer is a
  /// delivery or a pickup, not both (has_insertion_test()). There the judge's checks reduce to the
  /// two totals at most 1, the route's length within the limit (each step's length plus the leg
  /// home is at most the whole closed route's, by the triangle inequality) and, under B, no
  /// delivery after a pickup; each must hold with a margin above float32 round-off. False where
  /// it cannot tell: then the caller walks the route.
  bool surely_allows(const RouteSummary& route, int c, int pos, double added_length) const;
  /// Whether surely_allows can ever say yes on this instance.
  bool has_insertion_test() const { return insertion_test_; }

  /// Cost of a route as the env charges it: the leg out of the depot, the legs between
  /// customers and, unless open, the leg back (Problem::leg, summed in double).
  double route_cost(const int* customers, int count) const;

  const Problem& problem() const { return p_; }

 private:
  const Problem& p_;
  bool open_;
  float closed_;          ///< 1 for closed routes, 0 for open (the env multiplies by it)
  bool has_backhaul_, has_limit_, has_tw_, mixed_;
  bool insertion_test_ = false;
};

/// Replays a whole tour in the env's encoding (customers, single 0 between routes, no leading or
/// trailing 0) with the env's global state: every customer once, every move allowed, the final
/// return allowed. On failure `why` (if given) names the position and the reason.
bool tour_feasible(const Problem& problem, const std::vector<int>& tour, std::string* why = nullptr);

/// The tour's length under the env's cost function (double accumulation of float32 legs).
double tour_cost(const Problem& problem, const std::vector<int>& tour);

}  // namespace nco::solver
