#include "solver/hgs_individual.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace nco::solver {

HgsData::HgsData(const Problem& p, const HgsParameters& params)
    : problem(p),
      parameters(params),
      rules(p),
      open(p.variant.open),
      ordered(p.variant.backhaul && !p.variant.mixed && p.protocol == Protocol::RouteFinder),
      mixed(p.variant.mixed),
      has_limit(p.variant.limit),
      limit(p.variant.limit ? static_cast<double>(p.route_limit) : std::numeric_limits<double>::infinity()),
      has_tw(p.variant.tw),
      sequenced(p.variant.tw || p.variant.mixed) {
  if (has_tw) {
    for (int i = 0; i <= p.n; ++i) {
      window_start.push_back(p.tw_start[static_cast<std::size_t>(i)]);
      window_end.push_back(p.tw_end[static_cast<std::size_t>(i)]);
      service.push_back(p.service[static_cast<std::size_t>(i)]);
    }
  }
  const int n = p.n;
  stride_ = static_cast<std::size_t>(n) + 1;
  cost_.resize(stride_ * stride_);
  for (int a = 0; a <= n; ++a) {
    for (int b = 0; b <= n; ++b) {
      cost_[static_cast<std::size_t>(a) * stride_ + static_cast<std::size_t>(b)] =
          open && b == 0 ? 0.0 : static_cast<double>(p.leg(a, b));
    }
  }
  demand.resize(static_cast<std::size_t>(n) + 1);
  pickup.assign(static_cast<std::size_t>(n) + 1, 0.0);
  angle.resize(static_cast<std::size_t>(n) + 1);
  for (int i = 0; i <= n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    demand[k] = static_cast<double>(p.linehaul[k]);
    if (p.variant.backhaul) pickup[k] = static_cast<double>(p.backhaul[k]);
    for (const double amount : {demand[k], pickup[k]}) {
      max_demand = std::max(max_demand, amount);
      if (amount > 0) min_demand = std::min(min_demand, amount);
    }
    if (!p.x.empty()) {
      angle[static_cast<std::size_t>(i)] = std::atan2(static_cast<double>(p.y[static_cast<std::size_t>(i)]) - p.y[0],
                                                      static_cast<double>(p.x[static_cast<std::size_t>(i)]) - p.x[0]);
    }
    for (int j = 0; j <= n; ++j) max_leg = std::max(max_leg, leg(i, j));
  }
  // Each customer's `granular` nearest, made symmetric: if j is among i's nearest, i is j's
  // neighbour too (Vidal's correlated vertices). With time windows "nearest" also weighs the least
  // waiting and time warp of going from one to the other directly (Vidal et al. 2013: 0.2 per unit
  // of waiting, 1 per unit of warp), the nearer of the two directions: customers close by whose
  // windows do not fit each other are poor partners for a move.
  auto directed = [&](int a, int b) {
    const auto i = static_cast<std::size_t>(a), j = static_cast<std::size_t>(b);
    const double t = travel(a, b), leave_earliest = window_start[i] + service[i] + t;
    return leg(a, b) + 0.2 * std::max(window_start[j] - (window_end[i] + service[i] + t), 0.0) +
           1.0 * std::max(leave_earliest - window_end[j], 0.0);
  };
  auto proximity = [&](int a, int b) { return has_tw ? std::min(directed(a, b), directed(b, a)) : leg(a, b); };
  std::vector<std::vector<char>> related(static_cast<std::size_t>(n) + 1, std::vector<char>(static_cast<std::size_t>(n) + 1, 0));
  std::vector<int> order;
  for (int i = 1; i <= n; ++i) {
    order.clear();
    for (int j = 1; j <= n; ++j) {
      if (j != i) order.push_back(j);
    }
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return proximity(i, a) < proximity(i, b); });
    const int keep = std::min<int>(params.granular, static_cast<int>(order.size()));
    for (int k = 0; k < keep; ++k) {
      related[static_cast<std::size_t>(i)][static_cast<std::size_t>(order[static_cast<std::size_t>(k)])] = 1;
      related[static_cast<std::size_t>(order[static_cast<std::size_t>(k)])][static_cast<std::size_t>(i)] = 1;
    }
  }
  neighbours.resize(static_cast<std::size_t>(n) + 1);
  for (int i = 1; i <= n; ++i) {
    for (int j = 1; j <= n; ++j) {
      if (related[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)]) neighbours[static_cast<std::size_t>(i)].push_back(j);
    }
  }
}

RouteLoad HgsData::measure(const std::vector<int>& route) const {
  RouteLoad r;
  int previous = 0;
  for (const int c : route) {
    r.linehaul += demand[static_cast<std::size_t>(c)];
    r.backhaul += pickup[static_cast<std::size_t>(c)];
    r.length += leg(previous, c);
    previous = c;
  }
  if (!route.empty()) r.length += leg(previous, 0);
  if (sequenced && !route.empty()) {
    const RouteSegment visits = segment_of(route);
    if (has_tw) r.warp = warp_from_depot(visits);
    if (mixed) r.peak = std::max(0.0, visits.peak);  // 0: no delivery
  }
  return r;
}

RouteSegment HgsData::segment_of(const std::vector<int>& route) const {
  RouteSegment visits = visit(route[0]);
  for (std::size_t k = 1; k < route.size(); ++k) visits = RouteSegment::join(visits, visit(route[k]), travel(route[k - 1], route[k]));
  return visits;
}

double HgsData::warp_of(const std::vector<int>& route) const {
  return route.empty() ? 0.0 : warp_from_depot(segment_of(route));
}

double HgsData::route_excess(const std::vector<int>& route, const RouteLoad& load) const {
  const double over = excess(load);
  // Well inside every bound the judge agrees (float32 sums stay within ~1e-5 of these doubles).
  // Windows are compared strictly in float32 by RouteFinder's rules: no margin is clear there.
  const bool clear = load.linehaul <= 1.0 - 1e-4 && load.backhaul <= 1.0 - 1e-4 && load.peak <= 1.0 - 1e-4 &&
                     (!has_limit || load.length <= limit - 1e-4 * std::max(1.0, limit)) && !has_tw;
  if (over > 0.0 || clear || load.warp > 0.0) return over;  // late somewhere: the warp says so
  return rules.route_feasible(route.data(), static_cast<int>(route.size())) ? 0.0 : min_demand;
}

bool HgsData::keeps_order(const std::vector<int>& route) const {
  if (!ordered) return true;
  bool collecting = false;
  for (const int c : route) {
    if (collecting && !is_pickup(c)) return false;
    collecting = collecting || is_pickup(c);
  }
  return true;
}

bool HgsData::applies(const Problem& p) {
  const Variant& v = p.variant;
  if (v.backhaul) {
    if (p.protocol != Protocol::RouteFinder) return false;  // MVMoE's pickups mix freely with deliveries
    for (int c = 1; c <= p.n && !v.mixed; ++c) {
      if ((p.linehaul[static_cast<std::size_t>(c)] > 0) == (p.backhaul[static_cast<std::size_t>(c)] > 0)) return false;
    }
  }
  // The limit is on the length and the search prices the cost: the two must be one number.
  if (v.limit && !p.leg_cost.empty()) return false;
  for (int i = 0; i <= p.n; ++i) {
    for (int j = 0; j < i; ++j) {
      if (p.leg(i, j) != p.leg(j, i)) return false;
    }
  }
  return true;
}

void HgsIndividual::evaluate(const HgsData& data, Penalty penalty) {
  const int n = data.problem.n;
  routes.erase(std::remove_if(routes.begin(), routes.end(), [](const auto& r) { return r.empty(); }), routes.end());
  successor.assign(static_cast<std::size_t>(n) + 1, 0);
  predecessor.assign(static_cast<std::size_t>(n) + 1, 0);
  distance = 0.0;
  excess = 0.0;
  warp = 0.0;
  for (const auto& route : routes) {
    int previous = 0;
    for (const int c : route) {
      distance += data.leg(previous, c);
      predecessor[static_cast<std::size_t>(c)] = previous;
      if (previous != 0) successor[static_cast<std::size_t>(previous)] = c;
      previous = c;
    }
    distance += data.leg(previous, 0);
    const RouteLoad load = data.measure(route);
    excess += data.route_excess(route, load);
    warp += load.warp;
  }
  feasible = excess == 0.0 && warp == 0.0;
  reprice(penalty);
}

double route_angle(const HgsData& data, const std::vector<int>& route) {
  double sx = 0.0, sy = 0.0;
  for (const int c : route) {
    sx += std::cos(data.angle[static_cast<std::size_t>(c)]);
    sy += std::sin(data.angle[static_cast<std::size_t>(c)]);
  }
  return std::atan2(sy, sx);
}

void HgsIndividual::giant_from_routes(const HgsData& data) {
  std::vector<std::pair<double, std::size_t>> by_angle;
  for (std::size_t r = 0; r < routes.size(); ++r) by_angle.emplace_back(route_angle(data, routes[r]), r);
  std::sort(by_angle.begin(), by_angle.end());
  giant.clear();
  for (const auto& [a, r] : by_angle) giant.insert(giant.end(), routes[r].begin(), routes[r].end());
}

double HgsIndividual::mean_distance_to_closest(int count) const {
  const int k = std::min<int>(count, static_cast<int>(proximity.size()));
  if (k == 0) return 0.0;
  double sum = 0.0;
  for (int i = 0; i < k; ++i) sum += proximity[static_cast<std::size_t>(i)].first;
  return sum / k;
}

double broken_pairs_distance(const HgsIndividual& a, const HgsIndividual& b, int customers) {
  int differences = 0;
  for (int j = 1; j <= customers; ++j) {
    const auto u = static_cast<std::size_t>(j);
    if (a.successor[u] != b.successor[u] && a.successor[u] != b.predecessor[u]) ++differences;
    if (a.predecessor[u] == 0 && b.predecessor[u] != 0 && b.successor[u] != 0) ++differences;
  }
  return static_cast<double>(differences) / customers;
}

}  // namespace nco::solver
