#include "solver/route_rules.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace nco::solver {

namespace {

// The env adds its tolerance as a float32 scalar (a double scalar meets a float32 tensor).
constexpr float kEps = static_cast<float>(mvmoe::kEps);
constexpr float kOnePlusEps = static_cast<float>(1.0 + mvmoe::kEps);

}  // namespace

RouteRules::RouteRules(const Problem& problem)
    : p_(problem),
      open_(problem.variant.open),
      closed_(problem.variant.open ? 0.0f : 1.0f),
      has_backhaul_(problem.variant.backhaul),
      has_limit_(problem.variant.limit),
      has_tw_(problem.variant.tw),
      mixed_(problem.variant.mixed) {
  bool pure = true;  // every customer a delivery or a pickup, not both
  for (int c = 1; c <= p_.n; ++c) {
    pure = pure && ((p_.linehaul[static_cast<std::size_t>(c)] > 0) != (p_.backhaul[static_cast<std::size_t>(c)] > 0));
  }
  insertion_test_ = p_.protocol == Protocol::RouteFinder && !has_tw_ && !mixed_ && pure;
}

VehicleState RouteRules::at_depot(bool deliveries_left) const {
  VehicleState s;
  if (p_.protocol == Protocol::Mvmoe && has_backhaul_ && !deliveries_left) s.load = 0.0f;
  return s;
}

bool RouteRules::can_visit(const VehicleState& s, int node) const {
  const std::size_t j = static_cast<std::size_t>(node);
  const float from_current = p_.d(s.current, node);
  const float to_depot = p_.d(0, node);
  if (p_.protocol == Protocol::Mvmoe) {
    if (node == 0 && s.current == 0) return false;  // the depot counts as visited while standing on it
    if (s.load + kEps < p_.demand[j]) return false;
    if (s.load - p_.demand[j] > kOnePlusEps) return false;
    const bool exempt = node == 0 && open_;  // open routes need no return leg
    if (has_limit_ && !exempt && (s.length + from_current) + to_depot * closed_ > p_.route_limit + kEps) return false;
    if (has_tw_) {
      const float arrival = std::max(s.time + from_current, p_.tw_start[j]);
      if (!exempt && arrival > p_.tw_end[j] + kEps) return false;
      if (!open_ && (arrival + p_.service[j]) + to_depot > p_.tw_end[0] + kEps) return false;
    }
    return true;
  }
  // RouteFinder: the depot is always allowed from a customer (the env's depot override).
  if (node == 0) return s.current != 0;
  const float linehaul = p_.linehaul[j], backhaul = p_.backhaul[j];
  const bool delivery_over = linehaul + s.used_linehaul > 1.0f;
  const bool pickup_over = backhaul + s.used_backhaul > 1.0f;
  if (mixed_) {
    if (delivery_over || pickup_over || linehaul > 1.0f - s.used_backhaul) return false;
  } else {
    const bool carrying_pickup = p_.backhaul[static_cast<std::size_t>(s.current)] > 0;
    const bool delivery_ok = linehaul > 0 && !delivery_over && !carrying_pickup;
    const bool pickup_ok = backhaul > 0 && !pickup_over;
    if (!delivery_ok && !pickup_ok) return false;
  }
  if (has_limit_ && (s.length + from_current) + to_depot * closed_ > p_.route_limit) return false;
  if (has_tw_) {
    const float arrival = s.time + from_current;
    if (!(arrival < p_.tw_end[j])) return false;
    const float back = ((std::max(arrival, p_.tw_start[j]) + p_.service[j]) + to_depot) * closed_;
    if (!(back < p_.tw_end[0])) return false;
  }
  return true;
}

void RouteRules::visit(VehicleState& s, int node) const {
  const std::size_t j = static_cast<std::size_t>(node);
  const float step = p_.d(s.current, node);
  if (p_.protocol == Protocol::Mvmoe) {
    s.load = s.load - p_.demand[j];
    if (has_tw_) s.time = std::max(s.time + step, p_.tw_start[j]) + p_.service[j];
  } else {
    s.time = std::max(s.time + step, p_.tw_start[j]) + p_.service[j];
    s.used_linehaul = s.used_linehaul + p_.linehaul[j];
    s.used_backhaul = s.used_backhaul + p_.backhaul[j];
  }
  s.length = s.length + step;
  s.current = node;
}

bool RouteRules::can_return(const VehicleState& s) const { return can_visit(s, 0); }

bool RouteRules::continue_feasible(VehicleState s, const int* customers, int count) const {
  for (int k = 0; k < count; ++k) {
    if (!can_visit(s, customers[k])) return false;
    visit(s, customers[k]);
  }
  return can_return(s);
}

int RouteRules::first_violation(const int* customers, int count) const {
  bool has_delivery = false;
  for (int k = 0; k < count && !has_delivery; ++k) has_delivery = p_.demand[static_cast<std::size_t>(customers[k])] > 0;
  VehicleState s = at_depot(has_delivery);
  for (int k = 0; k < count; ++k) {
    if (!can_visit(s, customers[k])) return k;
    visit(s, customers[k]);
  }
  return can_return(s) ? -1 : count - 1;
}

bool RouteRules::route_feasible(const int* customers, int count) const { return first_violation(customers, count) < 0; }

double RouteRules::lateness_margin() const {
  return 1e-3 * std::max(1.0, std::fabs(static_cast<double>(p_.tw_end[0])));
}

void RouteRules::latest_arrivals(const int* customers, int count, std::vector<double>& latest) const {
  // From the depot back along the route, with the judge's comparisons: under MVMoE the window and
  // the return are checked on the arrival after waiting, with the tolerance; under RouteFinder the
  // window on the arrival before waiting, the return after.
  const double inf = std::numeric_limits<double>::infinity();
  const bool mvmoe_rules = p_.protocol == Protocol::Mvmoe;
  const double eps = mvmoe_rules ? mvmoe::kEps : 0.0;
  const double depot_end = static_cast<double>(p_.tw_end[0]) + eps;
  const double margin = lateness_margin();
  latest.assign(static_cast<std::size_t>(std::max(0, count)), -inf);
  double next_latest = open_ ? inf : depot_end;  // arrival back at the depot
  for (int k = count; k-- > 0;) {
    const int node = customers[k];
    const std::size_t j = static_cast<std::size_t>(node);
    const int next = k + 1 < count ? customers[k + 1] : 0;
    const double service = p_.service[j], start = p_.tw_start[j], end = static_cast<double>(p_.tw_end[j]) + eps;
    // The latest start of service (arrival after waiting) that keeps the return and what follows.
    double serve_by = next_latest - service - p_.d(node, next);
    if (!open_) serve_by = std::min(serve_by, depot_end - service - p_.d(node, 0));
    if (mvmoe_rules) serve_by = std::min(serve_by, end);
    if (serve_by < start - margin) break;  // no arrival works here, nor anywhere before
    latest[static_cast<std::size_t>(k)] = mvmoe_rules ? serve_by : std::min(serve_by, end);
    next_latest = latest[static_cast<std::size_t>(k)];
  }
}

RouteSummary RouteRules::summarize(const int* customers, int count) const {
  RouteSummary r;
  r.first_pickup = count;
  int prev = 0;
  for (int k = 0; k < count; ++k) {
    const std::size_t c = static_cast<std::size_t>(customers[k]);
    r.linehaul += p_.linehaul[c];
    r.backhaul += p_.backhaul[c];
    r.length += p_.d(prev, customers[k]);
    if (p_.backhaul[c] > 0 && r.first_pickup == count) r.first_pickup = k;
    if (p_.linehaul[c] > 0) r.last_delivery = k;
    prev = customers[k];
  }
  if (count > 0 && !open_) r.length += p_.d(prev, 0);
  return r;
}

bool RouteRules::surely_allows(const RouteSummary& route, int c, int pos, double added_length) const {
  if (!insertion_test_) return false;
  // Float32 sums of a route's positive fractions stay within ~1e-5 of the double sums (a few
  // hundred additions at 6e-8 each); the lengths' triangle inequality holds for float32 legs up
  // to a few units in the last place per leg: 1e-4 (of the limit, if larger) covers both.
  constexpr double kSlack = 1e-4;
  const std::size_t j = static_cast<std::size_t>(c);
  const bool delivery = p_.linehaul[j] > 0;
  if (route.linehaul + p_.linehaul[j] > 1.0 - kSlack || route.backhaul + p_.backhaul[j] > 1.0 - kSlack) return false;
  // B: deliveries first. A delivery goes where every customer before it is a delivery; a pickup
  // where no delivery follows it.
  if (has_backhaul_ && (delivery ? pos > route.first_pickup : pos <= route.last_delivery)) return false;
  if (has_limit_) {
    const double limit = static_cast<double>(p_.route_limit);
    if (route.length + added_length > limit - kSlack * std::max(1.0, limit)) return false;
  }
  return true;
}

double RouteRules::route_cost(const int* customers, int count) const {
  if (count == 0) return 0.0;
  double cost = p_.leg(0, customers[0]);
  for (int k = 1; k < count; ++k) cost += p_.leg(customers[k - 1], customers[k]);
  if (!open_) cost += p_.leg(customers[count - 1], 0);
  return cost;
}

bool tour_feasible(const Problem& problem, const std::vector<int>& tour, std::string* why) {
  const RouteRules rules(problem);
  auto fail = [&](std::size_t position, const std::string& reason) {
    if (why) *why = "position " + std::to_string(position) + ": " + reason;
    return false;
  };
  std::vector<char> visited(static_cast<std::size_t>(problem.nodes()), 0);
  int deliveries_left = 0;
  for (int i = 1; i <= problem.n; ++i) deliveries_left += problem.demand[static_cast<std::size_t>(i)] > 0;
  VehicleState s = rules.at_depot(deliveries_left > 0);
  for (std::size_t k = 0; k < tour.size(); ++k) {
    const int node = tour[k];
    if (node < 0 || node > problem.n) return fail(k, "node " + std::to_string(node) + " does not exist");
    if (node == 0) {
      if (!rules.can_return(s)) return fail(k, "the return to the depot from " + std::to_string(s.current) + " is not allowed");
      s = rules.at_depot(deliveries_left > 0);
      continue;
    }
    if (visited[static_cast<std::size_t>(node)]) return fail(k, "customer " + std::to_string(node) + " visited twice");
    if (!rules.can_visit(s, node)) {
      return fail(k, "customer " + std::to_string(node) + " is not allowed after " + std::to_string(s.current));
    }
    rules.visit(s, node);
    visited[static_cast<std::size_t>(node)] = 1;
    deliveries_left -= problem.demand[static_cast<std::size_t>(node)] > 0;
  }
  if (s.current != 0 && !rules.can_return(s)) return fail(tour.size(), "the final return to the depot is not allowed");
  for (int i = 1; i <= problem.n; ++i) {
    if (!visited[static_cast<std::size_t>(i)]) return fail(tour.size(), "customer " + std::to_string(i) + " is never served");
  }
  return true;
}

double tour_cost(const Problem& problem, const std::vector<int>& tour) {
  double cost = 0.0;
  int prev = 0;
  for (const int node : tour) {
    if (!(node == 0 && problem.variant.open)) cost += problem.leg(prev, node);
    prev = node;
  }
  if (prev != 0 && !problem.variant.open) cost += problem.leg(prev, 0);
  return cost;
}

}  // namespace nco::solver
