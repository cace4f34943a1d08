#include "solver/hgs_local_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.h"

namespace nco::solver {

namespace {

/// A move must gain more than this to be applied (costs are sums of float32 legs in double, so
/// a real gain is far larger; this only stops cycling on round-off).
constexpr double kGain = 1e-9;
constexpr int kTurn = 65536;

int positive_mod(int a) { return ((a % kTurn) + kTurn) % kTurn; }

// SWAP*'s new route: `nodes` without index `leaving` (-1: none), with `arriving` (0: none) after
// index `after` of the route as it was (-1: first), so "in place of" index i is after = i - 1.
std::vector<int> rebuilt_route(const std::vector<int>& nodes, int leaving, int arriving, int after) {
  std::vector<int> out;
  if (arriving > 0 && after == -1) out.push_back(arriving);
  for (int k = 0; k < static_cast<int>(nodes.size()); ++k) {
    if (k != leaving) out.push_back(nodes[static_cast<std::size_t>(k)]);
    if (arriving > 0 && k == after) out.push_back(arriving);
  }
  return out;
}

}  // namespace

HgsLocalSearch::HgsLocalSearch(const HgsData& data, Random& random)
    : data_(data), random_(random), neighbours_(data.neighbours) {
  const int n = data.problem.n;
  order_.resize(static_cast<std::size_t>(n));
  std::iota(order_.begin(), order_.end(), 1);
  route_of_.assign(static_cast<std::size_t>(n) + 1, -1);
  position_of_.assign(static_cast<std::size_t>(n) + 1, -1);
  insertion_.resize(static_cast<std::size_t>(n) + 1);
  removal_.resize(static_cast<std::size_t>(n) + 1);
}

void HgsLocalSearch::load(const HgsIndividual& individual) {
  routes_.clear();
  moves_ = 0;
  for (const auto& nodes : individual.routes) {
    if (nodes.empty()) continue;
    routes_.emplace_back();
    routes_.back().nodes = nodes;
  }
  for (int r = 0; r < static_cast<int>(routes_.size()); ++r) refresh(r);
  empty_route();
  tested_.assign(static_cast<std::size_t>(data_.problem.n) + 1, -1);
}

void HgsLocalSearch::refresh(int r) {
  Route& route = routes_[static_cast<std::size_t>(r)];
  const std::size_t size = route.nodes.size();
  route.cumulative.resize(size);
  route.distance_to.resize(size);
  Load load;
  double length = 0.0;
  route.first_pickup = static_cast<int>(size);
  for (std::size_t k = 0; k < size; ++k) {
    const int c = route.nodes[k];
    route_of_[static_cast<std::size_t>(c)] = r;
    position_of_[static_cast<std::size_t>(c)] = static_cast<int>(k);
    load = load + q(c);
    route.cumulative[k] = load;
    length += d(k == 0 ? 0 : route.nodes[k - 1], c);
    route.distance_to[k] = length;
    if (data_.is_pickup(c) && route.first_pickup == static_cast<int>(size)) route.first_pickup = static_cast<int>(k);
  }
  if (size > 0) length += d(route.nodes.back(), 0);
  route.load = load;
  route.length = length;
  double warp = 0.0, peak = 0.0;
  if (data_.sequenced) {
    summarise(route);
    if (size > 0 && data_.has_tw) warp = data_.warp_from_depot(route.head.back());
    if (size > 0 && data_.mixed) peak = std::max(0.0, route.head.back().peak);
  }
  route.penalty = penalty_.load * data_.route_excess(route.nodes, RouteLoad{load.linehaul, load.backhaul, length, warp, peak}) +
                  penalty_.warp * warp;
  route.modified = moves_;
  // The smallest arc of the circle holding every customer's polar angle (grown one customer at a
  // time towards the nearer side, as Vidal's CircleSector).
  for (std::size_t k = 0; k < route.nodes.size(); ++k) {
    const double a = data_.angle[static_cast<std::size_t>(route.nodes[k])];
    const int point = positive_mod(static_cast<int>(std::lround(a / (2.0 * M_PI) * kTurn)));
    if (k == 0) {
      route.sector_start = route.sector_end = point;
    } else if (positive_mod(point - route.sector_start) > positive_mod(route.sector_end - route.sector_start)) {
      if (positive_mod(point - route.sector_end) <= positive_mod(route.sector_start - point)) {
        route.sector_end = point;
      } else {
        route.sector_start = point;
      }
    }
  }
}

bool HgsLocalSearch::sectors_overlap(const Route& a, const Route& b) {
  return positive_mod(b.sector_start - a.sector_start) <= positive_mod(a.sector_end - a.sector_start) ||
         positive_mod(a.sector_start - b.sector_start) <= positive_mod(b.sector_end - b.sector_start);
}

int HgsLocalSearch::empty_route() {
  for (int r = 0; r < static_cast<int>(routes_.size()); ++r) {
    if (routes_[static_cast<std::size_t>(r)].nodes.empty()) return r;
  }
  routes_.emplace_back();
  refresh(static_cast<int>(routes_.size()) - 1);
  return static_cast<int>(routes_.size()) - 1;
}

bool HgsLocalSearch::inter_delta(int ru, int rv, double distance, double change_u, double change_v, const Load& new_load_u,
                                 const Load& new_load_v, double& delta) const {
  const Route& u = routes_[static_cast<std::size_t>(ru)];
  const Route& v = routes_[static_cast<std::size_t>(rv)];
  // Penalties are never negative, so a move whose distance change exceeds both routes' current
  // penalties cannot gain.
  if (distance >= u.penalty + v.penalty) return false;
  delta = distance + penalty_of(new_load_u, u.length + change_u) - u.penalty + penalty_of(new_load_v, v.length + change_v) -
          v.penalty;
  return true;
}

double HgsLocalSearch::intra_delta(int r, double distance) const {
  if (!data_.has_limit && !data_.sequenced) return distance;  // the loads do not change, nor does the penalty
  const Route& route = routes_[static_cast<std::size_t>(r)];
  return distance + penalty_of(route.load, route.length + distance) - route.penalty;
}

bool HgsLocalSearch::ordered(std::initializer_list<Piece> pieces) const {
  if (!data_.ordered) return true;
  // A piece of a route that keeps the order holds deliveries below the route's first pickup and
  // pickups from it on.
  bool collecting = false;
  for (const Piece& piece : pieces) {
    if (piece.last < piece.first) continue;
    const int first_pickup = routes_[static_cast<std::size_t>(piece.route)].first_pickup;
    const bool deliveries = piece.first < first_pickup, pickups = piece.last >= first_pickup;
    if ((piece.reversed && deliveries && pickups) || (collecting && deliveries)) return false;
    collecting = collecting || pickups;
  }
  return true;
}

void HgsLocalSearch::summarise(Route& route) const {
  const auto& nodes = route.nodes;
  const std::size_t size = nodes.size();
  for (auto* cache : {&route.head, &route.tail, &route.reversed_head, &route.reversed_tail}) cache->resize(size);
  for (std::size_t k = 0; k < size; ++k) {
    const RouteSegment one = data_.visit(nodes[k]);
    route.head[k] = k == 0 ? one : RouteSegment::join(route.head[k - 1], one, data_.travel(nodes[k - 1], nodes[k]));
    route.reversed_head[k] =
        k == 0 ? one : RouteSegment::join(one, route.reversed_head[k - 1], data_.travel(nodes[k], nodes[k - 1]));
  }
  for (std::size_t k = size; k-- > 0;) {
    const RouteSegment one = data_.visit(nodes[k]);
    route.tail[k] = k + 1 == size ? one : RouteSegment::join(one, route.tail[k + 1], data_.travel(nodes[k], nodes[k + 1]));
    route.reversed_tail[k] =
        k + 1 == size ? one : RouteSegment::join(route.reversed_tail[k + 1], one, data_.travel(nodes[k + 1], nodes[k]));
  }
}

RouteSegment HgsLocalSearch::segment_of(const Piece& piece) const {
  const Route& route = routes_[static_cast<std::size_t>(piece.route)];
  const int end = static_cast<int>(route.nodes.size()) - 1;
  const auto first = static_cast<std::size_t>(piece.first), last = static_cast<std::size_t>(piece.last);
  if (piece.first == 0) return piece.reversed ? route.reversed_head[last] : route.head[last];
  if (piece.last == end) return piece.reversed ? route.reversed_tail[first] : route.tail[first];
  const int step = piece.reversed ? -1 : 1;
  int k = piece.reversed ? piece.last : piece.first;
  const int stop = (piece.reversed ? piece.first : piece.last) + step;
  RouteSegment out = data_.visit(route.nodes[static_cast<std::size_t>(k)]);
  for (k += step; k != stop; k += step) {
    const int c = route.nodes[static_cast<std::size_t>(k)];
    out = RouteSegment::join(out, data_.visit(c), data_.travel(out.last, c));
  }
  return out;
}

double HgsLocalSearch::sequence_penalty(std::initializer_list<Piece> pieces) const {
  RouteSegment route;
  bool any = false;
  for (const Piece& piece : pieces) {
    if (piece.last < piece.first) continue;
    const RouteSegment next = segment_of(piece);
    route = any ? RouteSegment::join(route, next, data_.travel(route.last, next.first)) : next;
    any = true;
  }
  if (!any) return 0.0;
  return (data_.has_tw ? penalty_.warp * data_.warp_from_depot(route) : 0.0) + penalty_.load * data_.peak_excess(route);
}

double HgsLocalSearch::rebuilt_penalty(int r, int leaving, int arriving, int after) const {
  const int end = size_of(r) - 1;
  if (arriving == 0) return sequence_penalty({{r, 0, leaving - 1}, {r, leaving + 1, end}});
  const Piece one{route_of_[static_cast<std::size_t>(arriving)], position_of_[static_cast<std::size_t>(arriving)],
                  position_of_[static_cast<std::size_t>(arriving)]};
  if (leaving < 0) return sequence_penalty({{r, 0, after}, one, {r, after + 1, end}});
  if (after < leaving) return sequence_penalty({{r, 0, after}, one, {r, after + 1, leaving - 1}, {r, leaving + 1, end}});
  return sequence_penalty({{r, 0, leaving - 1}, {r, leaving + 1, after}, one, {r, after + 1, end}});
}

bool HgsLocalSearch::add_sequence_penalty(double& delta, std::initializer_list<Piece> new_u,
                                          std::initializer_list<Piece> new_v) const {
  if (!data_.sequenced) return true;
  // The penalty is never negative: when u's new route alone spends the gain, v's need not be joined.
  const double penalty_u = sequence_penalty(new_u);
  if (delta + penalty_u > -kGain) return false;
  delta += penalty_u + (new_v.size() > 0 ? sequence_penalty(new_v) : 0.0);
  return delta <= -kGain;
}

bool HgsLocalSearch::swap_adds_penalty(double& delta, int ru, int iu, int length_u, int rv, int iv, int length_v) const {
  if (!data_.sequenced) return true;
  if (ru != rv) {
    return add_sequence_penalty(delta, {{ru, 0, iu - 1}, {rv, iv, iv + length_v - 1}, {ru, iu + length_u, size_of(ru) - 1}},
                    {{rv, 0, iv - 1}, {ru, iu, iu + length_u - 1}, {rv, iv + length_v, size_of(rv) - 1}});
  }
  int first = iu, first_length = length_u, second = iv, second_length = length_v;
  if (first > second) {
    std::swap(first, second);
    std::swap(first_length, second_length);
  }
  return add_sequence_penalty(delta,
                              {{ru, 0, first - 1},
                               {ru, second, second + second_length - 1},
                               {ru, first + first_length, second - 1},
                               {ru, first, first + first_length - 1},
                               {ru, second + second_length, size_of(ru) - 1}},
                              {});
}

bool HgsLocalSearch::fits_order(int r, int c, int after, int skip) const {
  if (!data_.ordered) return true;
  const int first_pickup = routes_[static_cast<std::size_t>(r)].first_pickup;
  if (!data_.is_pickup(c)) {  // only deliveries at indices 0..after, `skip` aside
    const int pickups = std::max(0, after - first_pickup + 1) - (skip >= first_pickup && skip <= after ? 1 : 0);
    return pickups == 0;
  }
  // Only pickups from after + 1 on: no delivery at indices after + 1 .. first_pickup - 1.
  const int deliveries = std::max(0, first_pickup - after - 1) - (skip > after && skip < first_pickup ? 1 : 0);
  return deliveries == 0;
}

bool HgsLocalSearch::swap_keeps_order(int ru, int iu, int length_u, int rv, int iv, int length_v) const {
  if (ru != rv) {
    return ordered({{ru, 0, iu - 1}, {rv, iv, iv + length_v - 1}, {ru, iu + length_u, size_of(ru) - 1}}) &&
           ordered({{rv, 0, iv - 1}, {ru, iu, iu + length_u - 1}, {rv, iv + length_v, size_of(rv) - 1}});
  }
  int first = iu, first_length = length_u, second = iv, second_length = length_v;
  if (first > second) {
    std::swap(first, second);
    std::swap(first_length, second_length);
  }
  return ordered({{ru, 0, first - 1},
                  {ru, second, second + second_length - 1},
                  {ru, first + first_length, second - 1},
                  {ru, first, first + first_length - 1},
                  {ru, second + second_length, size_of(ru) - 1}});
}

void HgsLocalSearch::save(int ru, int rv) {
  saved_u_ = routes_[static_cast<std::size_t>(ru)].nodes;
  saved_v_ = routes_[static_cast<std::size_t>(rv)].nodes;
}

bool HgsLocalSearch::replace_routes(int ru, int rv, std::vector<int> new_u, std::vector<int> new_v) {
  save(ru, rv);
  routes_[static_cast<std::size_t>(ru)].nodes = std::move(new_u);
  routes_[static_cast<std::size_t>(rv)].nodes = std::move(new_v);
  return commit(ru, rv);
}

bool HgsLocalSearch::commit(int ru, int rv) {
  // Moves are priced by their loads in double; near the capacity the float32 judge has the last
  // word (RouteFinder compares strictly, so an exact fit can be refused), and a move that would
  // leave a route it refuses is undone.
  for (const int r : {ru, rv}) {
    const auto& nodes = routes_[static_cast<std::size_t>(r)].nodes;
    if (!data_.keeps_order(nodes)) throw Error("HGS's local search put a delivery after a pickup; this is a solver bug");
    const RouteLoad load = data_.measure(nodes);
    if (data_.excess(load) == 0.0 && data_.route_excess(nodes, load) > 0.0) {
      routes_[static_cast<std::size_t>(ru)].nodes = saved_u_;
      routes_[static_cast<std::size_t>(rv)].nodes = saved_v_;
      return false;
    }
  }
  ++moves_;
  refresh(ru);
  if (rv != ru) refresh(rv);
  improved_ = true;
  return true;
}

// Moves the segment of `length` customers starting at u (reversed or not) to after v.
bool HgsLocalSearch::relocate(int ru, int iu, int rv, int iv, int length, bool reversed) {
  if (iu + length > size_of(ru)) return false;
  if (ru == rv && iv >= iu - 1 && iv <= iu + length - 1) return false;  // v before or inside the segment
  const int u = at(ru, iu), last = at(ru, iu + length - 1), before = at(ru, iu - 1), after = at(ru, iu + length);
  const int v = at(rv, iv), y = at(rv, iv + 1);
  const int first_in = reversed ? last : u, last_in = reversed ? u : last;
  const double distance = d(before, after) - d(before, u) - d(last, after) + d(v, first_in) + d(last_in, y) - d(v, y);
  double delta = 0.0;
  if (ru != rv) {
    const Load moved = load_to(ru, iu + length - 1) - load_to(ru, iu - 1);
    // The segment's own legs leave u's route for v's (either way round they cost the same).
    const auto& to = routes_[static_cast<std::size_t>(ru)].distance_to;
    const double inside = to[static_cast<std::size_t>(iu + length - 1)] - to[static_cast<std::size_t>(iu)];
    if (!inter_delta(ru, rv, distance, d(before, after) - d(before, u) - d(last, after) - inside,
                     d(v, first_in) + d(last_in, y) - d(v, y) + inside, routes_[static_cast<std::size_t>(ru)].load - moved,
                     routes_[static_cast<std::size_t>(rv)].load + moved, delta)) {
      return false;
    }
  } else {
    delta = intra_delta(ru, distance);
  }
  if (delta > -kGain) return false;
  const Piece segment{ru, iu, iu + length - 1, reversed};
  const int end_u = size_of(ru) - 1, end_v = size_of(rv) - 1;
  const bool keeps = ru != rv ? ordered({{rv, 0, iv}, segment, {rv, iv + 1, end_v}})
                     : iv < iu ? ordered({{ru, 0, iv}, segment, {ru, iv + 1, iu - 1}, {ru, iu + length, end_u}})
                               : ordered({{ru, 0, iu - 1}, {ru, iu + length, iv}, segment, {ru, iv + 1, end_u}});
  if (!keeps) return false;
  if (data_.sequenced) {
    const bool gains =
        ru != rv ? add_sequence_penalty(delta, {{ru, 0, iu - 1}, {ru, iu + length, end_u}}, {{rv, 0, iv}, segment, {rv, iv + 1, end_v}})
        : iv < iu ? add_sequence_penalty(delta, {{ru, 0, iv}, segment, {ru, iv + 1, iu - 1}, {ru, iu + length, end_u}}, {})
                  : add_sequence_penalty(delta, {{ru, 0, iu - 1}, {ru, iu + length, iv}, segment, {ru, iv + 1, end_u}}, {});
    if (!gains) return false;
  }
  return apply_relocate(ru, iu, length, reversed, rv, iv);
}

bool HgsLocalSearch::swap_one(int ru, int iu, int rv, int iv) {
  if (iv < 0 || (ru == rv && std::abs(iu - iv) <= 1)) return false;
  const int u = at(ru, iu), pu = at(ru, iu - 1), x = at(ru, iu + 1);
  const int v = at(rv, iv), pv = at(rv, iv - 1), y = at(rv, iv + 1);
  const double distance =
      d(pu, v) + d(v, x) - d(pu, u) - d(u, x) + d(pv, u) + d(u, y) - d(pv, v) - d(v, y);
  double delta = ru == rv ? intra_delta(ru, distance) : 0.0;
  if (ru != rv && !inter_delta(ru, rv, distance, d(pu, v) + d(v, x) - d(pu, u) - d(u, x), d(pv, u) + d(u, y) - d(pv, v) - d(v, y),
                               routes_[static_cast<std::size_t>(ru)].load - q(u) + q(v),
                               routes_[static_cast<std::size_t>(rv)].load - q(v) + q(u), delta)) {
    return false;
  }
  if (delta > -kGain || !swap_keeps_order(ru, iu, 1, rv, iv, 1) || !swap_adds_penalty(delta, ru, iu, 1, rv, iv, 1)) return false;
  return apply_swap(ru, iu, 1, rv, iv, 1);
}

bool HgsLocalSearch::swap_pair_with_one(int ru, int iu, int rv, int iv) {
  if (iu + 1 >= size_of(ru) || iv < 0 || (ru == rv && iv >= iu - 1 && iv <= iu + 2)) return false;
  const int u = at(ru, iu), pu = at(ru, iu - 1), x = at(ru, iu + 1), xx = at(ru, iu + 2);
  const int v = at(rv, iv), pv = at(rv, iv - 1), y = at(rv, iv + 1);
  const double distance =
      d(pu, v) + d(v, xx) - d(pu, u) - d(x, xx) + d(pv, u) + d(x, y) - d(pv, v) - d(v, y);
  double delta = ru == rv ? intra_delta(ru, distance) : 0.0;
  if (ru != rv &&
      !inter_delta(ru, rv, distance, d(pu, v) + d(v, xx) - d(pu, u) - d(x, xx) - d(u, x),
                   d(pv, u) + d(x, y) - d(pv, v) - d(v, y) + d(u, x),
                   routes_[static_cast<std::size_t>(ru)].load - q(u) - q(x) + q(v),
                   routes_[static_cast<std::size_t>(rv)].load + q(u) + q(x) - q(v), delta)) {
    return false;
  }
  if (delta > -kGain || !swap_keeps_order(ru, iu, 2, rv, iv, 1) || !swap_adds_penalty(delta, ru, iu, 2, rv, iv, 1)) return false;
  return apply_swap(ru, iu, 2, rv, iv, 1);
}

bool HgsLocalSearch::swap_pairs(int ru, int iu, int rv, int iv) {
  if (iu + 1 >= size_of(ru) || iv < 0 || iv + 1 >= size_of(rv) || (ru == rv && std::abs(iu - iv) <= 2)) return false;
  const int u = at(ru, iu), pu = at(ru, iu - 1), x = at(ru, iu + 1), xx = at(ru, iu + 2);
  const int v = at(rv, iv), pv = at(rv, iv - 1), y = at(rv, iv + 1), yy = at(rv, iv + 2);
  const double distance =
      d(pu, v) + d(y, xx) - d(pu, u) - d(x, xx) + d(pv, u) + d(x, yy) - d(pv, v) - d(y, yy);
  double delta = ru == rv ? intra_delta(ru, distance) : 0.0;
  if (ru != rv &&
      !inter_delta(ru, rv, distance, d(pu, v) + d(y, xx) - d(pu, u) - d(x, xx) + d(v, y) - d(u, x),
                   d(pv, u) + d(x, yy) - d(pv, v) - d(y, yy) + d(u, x) - d(v, y),
                   routes_[static_cast<std::size_t>(ru)].load - q(u) - q(x) + q(v) + q(y),
                   routes_[static_cast<std::size_t>(rv)].load + q(u) + q(x) - q(v) - q(y), delta)) {
    return false;
  }
  if (delta > -kGain || !swap_keeps_order(ru, iu, 2, rv, iv, 2) || !swap_adds_penalty(delta, ru, iu, 2, rv, iv, 2)) return false;
  return apply_swap(ru, iu, 2, rv, iv, 2);
}

// Within one route, u before v: reverses the path from x to v.
bool HgsLocalSearch::two_opt(int ru, int iu, int rv, int iv) {
  if (ru != rv || iv < iu + 2) return false;
  const int u = at(ru, iu), x = at(ru, iu + 1), v = at(rv, iv), y = at(rv, iv + 1);
  double delta = intra_delta(ru, d(u, v) + d(x, y) - d(u, x) - d(v, y));
  if (delta > -kGain) return false;
  if (!ordered({{ru, 0, iu}, {ru, iu + 1, iv, true}, {ru, iv + 1, size_of(ru) - 1}})) return false;
  if (!add_sequence_penalty(delta, {{ru, 0, iu}, {ru, iu + 1, iv, true}, {ru, iv + 1, size_of(ru) - 1}}, {})) return false;
  save(ru, ru);
  auto& nodes = routes_[static_cast<std::size_t>(ru)].nodes;
  std::reverse(nodes.begin() + iu + 1, nodes.begin() + iv + 1);
  return commit(ru, ru);
}

// Open routes, time windows or mixed backhauls: reverses the route's customers up to u, so the
// route starts with u (where the leg home is free, or the windows or the load peak care, a route
// and its reverse differ).
bool HgsLocalSearch::reverse_head(int ru, int iu) {
  if (iu < 1) return false;
  const int first = at(ru, 0), u = at(ru, iu), x = at(ru, iu + 1);
  double delta = intra_delta(ru, d(0, u) + d(first, x) - d(0, first) - d(u, x));
  if (delta > -kGain) return false;
  if (!ordered({{ru, 0, iu, true}, {ru, iu + 1, size_of(ru) - 1}})) return false;
  if (!add_sequence_penalty(delta, {{ru, 0, iu, true}, {ru, iu + 1, size_of(ru) - 1}}, {})) return false;
  save(ru, ru);
  auto& nodes = routes_[static_cast<std::size_t>(ru)].nodes;
  std::reverse(nodes.begin(), nodes.begin() + iu + 1);
  return commit(ru, ru);
}

// Between routes: u's route ends with v's start reversed, v's route is u's end reversed then
// v's end.
bool HgsLocalSearch::two_opt_star_reversing(int ru, int iu, int rv, int iv) {
  if (ru == rv) return false;
  const int u = at(ru, iu), x = at(ru, iu + 1), v = at(rv, iv), y = at(rv, iv + 1);
  const Route& a = routes_[static_cast<std::size_t>(ru)];
  const Route& b = routes_[static_cast<std::size_t>(rv)];
  // Each route's share: u's route keeps its head, then v's head backwards to the depot; v's route
  // starts with u's tail backwards. Paths between customers cost the same either way; the legs
  // out of and back to the depot need not (open routes).
  const bool v_head = iv >= 0, u_tail = iu + 1 < size_of(ru);
  const int b_first = v_head ? b.nodes.front() : 0, a_last = u_tail ? a.nodes.back() : 0;
  const double head_v = v_head ? b.distance_to[static_cast<std::size_t>(iv)] : 0.0;  // depot .. v
  const double tail_u = u_tail ? tail_cost(ru, iu + 1) : 0.0;                          // x .. depot
  const double head_v_backwards = v_head ? head_v - d(0, b_first) + d(b_first, 0) : 0.0;
  const double tail_u_backwards = u_tail ? d(0, a_last) + tail_u - d(a_last, 0) : 0.0;
  const double change_u = d(u, v) + head_v_backwards - d(u, x) - tail_u;
  const double change_v = tail_u_backwards + d(x, y) - head_v - d(v, y);
  const double distance = data_.open ? change_u + change_v : d(u, v) + d(x, y) - d(u, x) - d(v, y);
  double delta = 0.0;
  if (!inter_delta(ru, rv, distance, change_u, change_v, load_to(ru, iu) + load_to(rv, iv),
                   a.load - load_to(ru, iu) + b.load - load_to(rv, iv), delta) ||
      delta > -kGain) {
    return false;
  }
  if (!ordered({{ru, 0, iu}, {rv, 0, iv, true}}) || !ordered({{ru, iu + 1, size_of(ru) - 1, true}, {rv, iv + 1, size_of(rv) - 1}}) ||
      !add_sequence_penalty(delta, {{ru, 0, iu}, {rv, 0, iv, true}}, {{ru, iu + 1, size_of(ru) - 1, true}, {rv, iv + 1, size_of(rv) - 1}})) {
    return false;
  }
  std::vector<int> new_u(a.nodes.begin(), a.nodes.begin() + iu + 1);
  new_u.insert(new_u.end(), b.nodes.rend() - (iv + 1), b.nodes.rend());
  std::vector<int> new_v(a.nodes.rbegin(), a.nodes.rend() - (iu + 1));
  new_v.insert(new_v.end(), b.nodes.begin() + iv + 1, b.nodes.end());
  return replace_routes(ru, rv, std::move(new_u), std::move(new_v));
}

// Between routes: the ends after u and after v change places.
bool HgsLocalSearch::two_opt_star(int ru, int iu, int rv, int iv) {
  if (ru == rv) return false;
  const int u = at(ru, iu), x = at(ru, iu + 1), v = at(rv, iv), y = at(rv, iv + 1);
  const double distance = d(u, y) + d(v, x) - d(u, x) - d(v, y);
  const Route& a = routes_[static_cast<std::size_t>(ru)];
  const Route& b = routes_[static_cast<std::size_t>(rv)];
  const double tail_u = tail_cost(ru, iu + 1), tail_v = tail_cost(rv, iv + 1);  // from x, from y
  double delta = 0.0;
  if (!inter_delta(ru, rv, distance, d(u, y) + tail_v - d(u, x) - tail_u, d(v, x) + tail_u - d(v, y) - tail_v,
                   load_to(ru, iu) + b.load - load_to(rv, iv), load_to(rv, iv) + a.load - load_to(ru, iu), delta) ||
      delta > -kGain) {
    return false;
  }
  if (!ordered({{ru, 0, iu}, {rv, iv + 1, size_of(rv) - 1}}) || !ordered({{rv, 0, iv}, {ru, iu + 1, size_of(ru) - 1}}) ||
      !add_sequence_penalty(delta, {{ru, 0, iu}, {rv, iv + 1, size_of(rv) - 1}}, {{rv, 0, iv}, {ru, iu + 1, size_of(ru) - 1}})) {
    return false;
  }
  std::vector<int> new_u(a.nodes.begin(), a.nodes.begin() + iu + 1);
  new_u.insert(new_u.end(), b.nodes.begin() + iv + 1, b.nodes.end());
  std::vector<int> new_v(b.nodes.begin(), b.nodes.begin() + iv + 1);
  new_v.insert(new_v.end(), a.nodes.begin() + iu + 1, a.nodes.end());
  return replace_routes(ru, rv, std::move(new_u), std::move(new_v));
}

bool HgsLocalSearch::apply_relocate(int ru, int iu, int length, bool reversed, int rv, int iv) {
  save(ru, rv);
  auto& from = routes_[static_cast<std::size_t>(ru)].nodes;
  std::vector<int> segment(from.begin() + iu, from.begin() + iu + length);
  if (reversed) std::reverse(segment.begin(), segment.end());
  from.erase(from.begin() + iu, from.begin() + iu + length);
  auto& into = routes_[static_cast<std::size_t>(rv)].nodes;
  const int at_index = ru == rv && iv > iu ? iv - length + 1 : iv + 1;
  into.insert(into.begin() + at_index, segment.begin(), segment.end());
  return commit(ru, rv);
}

bool HgsLocalSearch::apply_swap(int ru, int iu, int length_u, int rv, int iv, int length_v) {
  save(ru, rv);
  if (ru != rv) {
    auto& a = routes_[static_cast<std::size_t>(ru)].nodes;
    auto& b = routes_[static_cast<std::size_t>(rv)].nodes;
    const std::vector<int> from_a(a.begin() + iu, a.begin() + iu + length_u);
    const std::vector<int> from_b(b.begin() + iv, b.begin() + iv + length_v);
    a.erase(a.begin() + iu, a.begin() + iu + length_u);
    a.insert(a.begin() + iu, from_b.begin(), from_b.end());
    b.erase(b.begin() + iv, b.begin() + iv + length_v);
    b.insert(b.begin() + iv, from_a.begin(), from_a.end());
  } else {
    auto& nodes = routes_[static_cast<std::size_t>(ru)].nodes;
    int first = iu, first_length = length_u, second = iv, second_length = length_v;
    if (first > second) {
      std::swap(first, second);
      std::swap(first_length, second_length);
    }
    std::vector<int> out(nodes.begin(), nodes.begin() + first);
    out.insert(out.end(), nodes.begin() + second, nodes.begin() + second + second_length);
    out.insert(out.end(), nodes.begin() + first + first_length, nodes.begin() + second);
    out.insert(out.end(), nodes.begin() + first, nodes.begin() + first + first_length);
    out.insert(out.end(), nodes.begin() + second + second_length, nodes.end());
    nodes = std::move(out);
  }
  return commit(ru, rv);
}

void HgsLocalSearch::ThreeBest::offer(double c, int p) {
  if (position[2] != -2 && c >= cost[2]) return;
  int k = 2;
  while (k > 0 && (position[k - 1] == -2 || c < cost[k - 1])) {
    position[k] = position[k - 1];
    cost[k] = cost[k - 1];
    --k;
  }
  position[k] = p;
  cost[k] = c;
}

// For each customer of route `from`: its removal gain and its three cheapest positions in `into`.
void HgsLocalSearch::best_insertions(int from, int into) {
  const int size_into = size_of(into);
  for (int i = 0; i < size_of(from); ++i) {
    const int c = at(from, i);
    removal_[static_cast<std::size_t>(c)] = d(at(from, i - 1), at(from, i + 1)) - d(at(from, i - 1), c) - d(c, at(from, i + 1));
    ThreeBest& best = insertion_[static_cast<std::size_t>(c)];
    best = ThreeBest{};
    // Under B the positions that keep the order are one stretch: a delivery goes at most after
    // the last delivery, a pickup at least after it (fits_order without a customer leaving).
    int first = -1, last = size_into - 1;
    if (data_.ordered) {
      const int last_delivery = routes_[static_cast<std::size_t>(into)].first_pickup - 1;
      (data_.is_pickup(c) ? first : last) = last_delivery;
    }
    for (int p = first; p <= last; ++p) {
      const int a = at(into, p), b = at(into, p + 1);
      best.offer(d(a, c) + d(c, b) - d(a, b), p);
    }
  }
}

// SWAP* (Vidal 2022): u and v change routes, each inserted at its best position in the other route
// (not necessarily where the other was); also the plain relocations of either, whose best
// positions are known already. The best such move is applied if it gains.
bool HgsLocalSearch::swap_star(int ru, int rv) {
  best_insertions(ru, rv);
  best_insertions(rv, ru);
  const Route& a = routes_[static_cast<std::size_t>(ru)];
  const Route& b = routes_[static_cast<std::size_t>(rv)];
  // Cheapest insertion of c into `route` once `gone` (at index ig) has left it: among the three
  // best positions, the first not next to `gone`, or in `gone`'s place.
  auto insert_without = [&](int c, int route, int ig, int& position) {
    const ThreeBest& best = insertion_[static_cast<std::size_t>(c)];
    double cost = std::numeric_limits<double>::infinity();
    position = -2;
    for (int k = 0; k < 3 && best.position[k] != -2; ++k) {
      if (best.position[k] != ig && best.position[k] != ig - 1) {
        position = best.position[k];
        cost = best.cost[k];
        break;
      }
    }
    const double in_place = d(at(route, ig - 1), c) + d(c, at(route, ig + 1)) - d(at(route, ig - 1), at(route, ig + 1));
    if (fits_order(route, c, ig - 1, ig) && (position == -2 || in_place < cost)) {
      position = ig - 1;
      cost = in_place;
    }
    return cost;
  };
  double best_delta = -kGain;
  int best_u = -1, best_v = -1, position_u = -2, position_v = -2;  // u goes after position_u of route v
  for (int iu = 0; iu < size_of(ru); ++iu) {
    const int u = at(ru, iu);
    for (int iv = 0; iv < size_of(rv); ++iv) {
      const int v = at(rv, iv);
      const double removal_u = removal_[static_cast<std::size_t>(u)], removal_v = removal_[static_cast<std::size_t>(v)];
      const Load load_a = a.load + q(v) - q(u), load_b = b.load + q(u) - q(v);
      // Insertions cost at least 0 (triangle inequality), so the lengths without them bound the
      // penalties from below.
      double penalties = penalty_of(load_a, a.length + removal_u) - a.penalty + penalty_of(load_b, b.length + removal_v) - b.penalty;
      const double removals = removal_u + removal_v;
      if (penalties + removals >= best_delta) continue;
      int pu = -2, pv = -2;
      const double insert_u = insert_without(u, rv, iv, pu), insert_v = insert_without(v, ru, iu, pv);
      if (data_.has_limit) {
        penalties = penalty_of(load_a, a.length + removal_u + insert_v) - a.penalty +
                    penalty_of(load_b, b.length + removal_v + insert_u) - b.penalty;
      }
      double delta = penalties + removals + insert_u + insert_v;
      if (data_.sequenced && delta < best_delta) {
        const double penalty_a = rebuilt_penalty(ru, iu, v, pv);  // never negative, as above
        delta = delta + penalty_a >= best_delta ? std::numeric_limits<double>::infinity()
                                                : delta + penalty_a + rebuilt_penalty(rv, iv, u, pu);
      }
      if (delta < best_delta) {
        best_delta = delta;
        best_u = iu;
        best_v = iv;
        position_u = pu;
        position_v = pv;
      }
    }
  }
  for (int iu = 0; iu < size_of(ru); ++iu) {
    const int u = at(ru, iu);
    const double removal = removal_[static_cast<std::size_t>(u)], insertion = insertion_[static_cast<std::size_t>(u)].cost[0];
    double delta = removal + insertion + penalty_of(a.load - q(u), a.length + removal) - a.penalty +
                   penalty_of(b.load + q(u), b.length + insertion) - b.penalty;
    if (data_.sequenced && delta < best_delta) {
      delta += rebuilt_penalty(ru, iu, 0, -2) + rebuilt_penalty(rv, -1, u, insertion_[static_cast<std::size_t>(u)].position[0]);
    }
    if (delta < best_delta) {
      best_delta = delta;
      best_u = iu;
      best_v = -1;
      position_u = insertion_[static_cast<std::size_t>(u)].position[0];
    }
  }
  for (int iv = 0; iv < size_of(rv); ++iv) {
    const int v = at(rv, iv);
    const double removal = removal_[static_cast<std::size_t>(v)], insertion = insertion_[static_cast<std::size_t>(v)].cost[0];
    double delta = removal + insertion + penalty_of(b.load - q(v), b.length + removal) - b.penalty +
                   penalty_of(a.load + q(v), a.length + insertion) - a.penalty;
    if (data_.sequenced && delta < best_delta) {
      delta += rebuilt_penalty(rv, iv, 0, -2) + rebuilt_penalty(ru, -1, v, insertion_[static_cast<std::size_t>(v)].position[0]);
    }
    if (delta < best_delta) {
      best_delta = delta;
      best_u = -1;
      best_v = iv;
      position_v = insertion_[static_cast<std::size_t>(v)].position[0];
    }
  }
  if (best_u < 0 && best_v < 0) return false;
  // Rebuild both routes: each loses its mover and gains the other's after the chosen position.
  const int u = best_u >= 0 ? at(ru, best_u) : 0, v = best_v >= 0 ? at(rv, best_v) : 0;
  std::vector<int> new_u = rebuilt_route(routes_[static_cast<std::size_t>(ru)].nodes, best_u, v, position_v);
  std::vector<int> new_v = rebuilt_route(routes_[static_cast<std::size_t>(rv)].nodes, best_v, u, position_u);
  return replace_routes(ru, rv, std::move(new_u), std::move(new_v));
}

bool HgsLocalSearch::try_pair(int ru, int iu, int rv, int iv, bool u_is_lower) {
  return relocate(ru, iu, rv, iv, 1, false) || relocate(ru, iu, rv, iv, 2, false) || relocate(ru, iu, rv, iv, 2, true) ||
         (u_is_lower && swap_one(ru, iu, rv, iv)) || swap_pair_with_one(ru, iu, rv, iv) ||
         (u_is_lower && swap_pairs(ru, iu, rv, iv)) || two_opt(ru, iu, rv, iv) || two_opt_star_reversing(ru, iu, rv, iv) ||
         two_opt_star(ru, iu, rv, iv);
}

// u right after the depot of route rv (v is that route's first customer).
bool HgsLocalSearch::try_after_depot(int ru, int iu, int rv) {
  return relocate(ru, iu, rv, -1, 1, false) || relocate(ru, iu, rv, -1, 2, false) || relocate(ru, iu, rv, -1, 2, true) ||
         two_opt_star_reversing(ru, iu, rv, -1) || two_opt_star(ru, iu, rv, -1);
}

void HgsLocalSearch::run(HgsIndividual& individual, Penalty penalty, Penalty evaluation_penalty) {
  penalty_ = penalty;
  load(individual);
  random_.shuffle(order_);
  // Reshuffling every neighbour list each run would cost O(n x granular); a random share of them
  // is enough to vary the order moves are found in (Vidal's choice).
  const int granular = std::max(1, data_.parameters.granular);
  for (std::size_t c = 1; c < neighbours_.size(); ++c) {
    if (random_.below(granular) == 0) random_.shuffle(neighbours_[c]);
  }
  std::vector<int> route_order;
  // At least three passes: moves into an empty route are tried from the second on, so the fleet
  // does not grow before the other moves have had their chance.
  for (int pass = 0;; ++pass) {
    improved_ = false;
    for (const int u : order_) {
      const int64_t last = tested_[static_cast<std::size_t>(u)];
      tested_[static_cast<std::size_t>(u)] = moves_;
      if (data_.open || data_.sequenced) reverse_head(route_of_[static_cast<std::size_t>(u)], position_of_[static_cast<std::size_t>(u)]);
      for (const int v : neighbours_[static_cast<std::size_t>(u)]) {
        const int ru = route_of_[static_cast<std::size_t>(u)], rv = route_of_[static_cast<std::size_t>(v)];
        if (pass > 0 && std::max(routes_[static_cast<std::size_t>(ru)].modified, routes_[static_cast<std::size_t>(rv)].modified) <= last) {
          continue;
        }
        const int iu = position_of_[static_cast<std::size_t>(u)], iv = position_of_[static_cast<std::size_t>(v)];
        if (try_pair(ru, iu, rv, iv, u < v)) continue;
        if (iv == 0) try_after_depot(ru, iu, rv);
      }
      if (pass > 0) {
        const int e = empty_route();
        const int ru = route_of_[static_cast<std::size_t>(u)], iu = position_of_[static_cast<std::size_t>(u)];
        relocate(ru, iu, e, -1, 1, false) || relocate(ru, iu, e, -1, 2, false) || relocate(ru, iu, e, -1, 2, true) ||
            two_opt_star(ru, iu, e, -1);
      }
    }
    route_order.resize(routes_.size());
    std::iota(route_order.begin(), route_order.end(), 0);
    random_.shuffle(route_order);
    for (const int ru : route_order) {
      const int64_t last = routes_[static_cast<std::size_t>(ru)].swap_star_tested;
      routes_[static_cast<std::size_t>(ru)].swap_star_tested = moves_;
      for (const int rv : route_order) {
        const Route& a = routes_[static_cast<std::size_t>(ru)];
        const Route& b = routes_[static_cast<std::size_t>(rv)];
        if (ru >= rv || a.nodes.empty() || b.nodes.empty()) continue;
        if (pass > 0 && std::max(a.modified, b.modified) <= last) continue;
        if (sectors_overlap(a, b)) swap_star(ru, rv);
      }
    }
    if (pass >= 2 && !improved_) break;
  }
  individual.routes.clear();
  for (const Route& route : routes_) {
    if (!route.nodes.empty()) individual.routes.push_back(route.nodes);
  }
  individual.evaluate(data_, evaluation_penalty);
  individual.giant_from_routes(data_);
}

bool HgsLocalSearch::repair(HgsIndividual& individual, Penalty penalty) {
  for (const double boost : {10.0, 100.0}) {
    run(individual, penalty * boost, penalty);
    if (individual.feasible) return true;
  }
  return false;
}

}  // namespace nco::solver
