#include "solver/hgs_crossover.h"

#include <algorithm>
#include <utility>

namespace nco::solver {

void ordered_crossover(const std::vector<int>& first, const std::vector<int>& second, std::vector<int>& child, Random& random) {
  const int n = static_cast<int>(first.size());
  child = first;
  if (n < 2) return;
  const int start = random.below(n);
  int end = random.below(n);
  while (end == start) end = random.below(n);
  std::vector<char> taken(static_cast<std::size_t>(n) + 1, 0);
  int j = start;
  for (; j % n != (end + 1) % n; ++j) {
    child[static_cast<std::size_t>(j % n)] = first[static_cast<std::size_t>(j % n)];
    taken[static_cast<std::size_t>(child[static_cast<std::size_t>(j % n)])] = 1;
  }
  for (int i = 1; i <= n; ++i) {
    const int c = second[static_cast<std::size_t>((end + i) % n)];
    if (taken[static_cast<std::size_t>(c)]) continue;
    child[static_cast<std::size_t>(j % n)] = c;
    ++j;
  }
}

namespace {

/// A parent's routes in order of their polar angle around the depot.
std::vector<const std::vector<int>*> routes_by_angle(const HgsData& data, const HgsIndividual& parent) {
  std::vector<std::pair<double, std::size_t>> keyed;
  for (std::size_t r = 0; r < parent.routes.size(); ++r) keyed.emplace_back(route_angle(data, parent.routes[r]), r);
  std::sort(keyed.begin(), keyed.end());
  std::vector<const std::vector<int>*> out;
  for (const auto& [angle, r] : keyed) out.push_back(&parent.routes[r]);
  return out;
}

/// What a route's excess costs at `penalty`: its loads' and length's excess and, where the order
/// matters, its time warp and load peak (`visits`: its customers joined in order).
double route_penalty(const HgsData& data, const RouteLoad& load, const RouteSegment& visits, Penalty penalty) {
  double over = data.excess(RouteLoad{load.linehaul, load.backhaul, load.length});
  double warp = 0.0;
  if (data.sequenced) {
    over += data.peak_excess(visits);
    if (data.has_tw) warp = data.warp_from_depot(visits);
  }
  return penalty.load * over + penalty.warp * warp;
}

/// What pricing an insertion into one route needs: its totals, its prefix and suffix summaries
/// (where the order matters), its penalty as it is and the positions that keep the B order.
struct InsertionSummary {
  RouteLoad load;
  std::vector<RouteSegment> prefix, suffix;
  double penalty = 0.0;
  std::size_t first_pickup = 0, after_last_delivery = 0;
};

InsertionSummary summarise(const HgsData& data, const std::vector<int>& route, Penalty penalty) {
  InsertionSummary out;
  const std::size_t size = route.size();
  out.load = data.measure(route);
  if (data.sequenced) {
    out.prefix.resize(size);
    out.suffix.resize(size);
    for (std::size_t k = 0; k < size; ++k) {
      const RouteSegment one = data.visit(route[k]);
      out.prefix[k] = k == 0 ? one : RouteSegment::join(out.prefix[k - 1], one, data.travel(route[k - 1], route[k]));
    }
    for (std::size_t k = size; k-- > 0;) {
      const RouteSegment one = data.visit(route[k]);
      out.suffix[k] = k + 1 == size ? one : RouteSegment::join(one, out.suffix[k + 1], data.travel(route[k], route[k + 1]));
    }
  }
  out.penalty = size == 0 ? 0.0 : route_penalty(data, out.load, data.sequenced ? out.prefix.back() : RouteSegment{}, penalty);
  out.first_pickup = size;
  if (data.ordered) {
    for (std::size_t k = 0; k < size; ++k) {
      if (data.is_pickup(route[k])) {
        out.first_pickup = std::min(out.first_pickup, k);
      } else {
        out.after_last_delivery = k + 1;
      }
    }
  }
  return out;
}

}  // namespace

// Each route's prefix and suffix summaries price its positions in O(1) each; only the route that
// received the last customer is summarised again.
void insert_cheapest(const HgsData& data, std::vector<std::vector<int>>& routes, const std::vector<int>& missing,
                     Penalty penalty) {
  std::vector<InsertionSummary> summaries;
  summaries.reserve(routes.size() + missing.size());
  for (const auto& route : routes) summaries.push_back(summarise(data, route, penalty));
  const auto q = [&](int c) { return RouteLoad{data.demand[static_cast<std::size_t>(c)], data.pickup[static_cast<std::size_t>(c)]}; };
  for (const int c : missing) {
    const RouteLoad alone{q(c).linehaul, q(c).backhaul, data.leg(0, c) + data.leg(c, 0)};
    double best = alone.length + route_penalty(data, alone, data.visit(c), penalty);
    std::size_t best_route = routes.size(), best_position = 0;
    for (std::size_t r = 0; r < routes.size(); ++r) {
      const auto& route = routes[r];
      const InsertionSummary& summary = summaries[r];
      const std::size_t size = route.size();
      std::size_t lowest = 0, highest = size;  // the positions (insert before index) that keep the order
      if (data.ordered) {
        if (data.is_pickup(c)) {
          lowest = summary.after_last_delivery;
        } else {
          highest = summary.first_pickup;
        }
      }
      const RouteLoad added{summary.load.linehaul + q(c).linehaul, summary.load.backhaul + q(c).backhaul, summary.load.length};
      for (std::size_t p = lowest; p <= highest; ++p) {
        const int before = p == 0 ? 0 : route[p - 1], after = p == size ? 0 : route[p];
        const double delta = data.leg(before, c) + data.leg(c, after) - data.leg(before, after);
        RouteLoad grown = added;
        grown.length += delta;
        RouteSegment visits;
        if (data.sequenced) {
          visits = data.visit(c);
          if (p > 0) visits = RouteSegment::join(summary.prefix[p - 1], visits, data.travel(before, c));
          if (p < size) visits = RouteSegment::join(visits, summary.suffix[p], data.travel(c, after));
        }
        const double cost = delta + route_penalty(data, grown, visits, penalty) - summary.penalty;
        if (cost < best) {
          best = cost;
          best_route = r;
          best_position = p;
        }
      }
    }
    if (best_route == routes.size()) {
      routes.push_back({c});
      summaries.push_back(summarise(data, routes.back(), penalty));
    } else {
      auto& route = routes[best_route];
      route.insert(route.begin() + static_cast<std::ptrdiff_t>(best_position), c);
      summaries[best_route] = summarise(data, route, penalty);
    }
  }
}

void selective_route_exchange(const HgsData& data, const HgsIndividual& first, const HgsIndividual& second,
                              HgsIndividual& child, Random& random, Penalty penalty) {
  const auto a = routes_by_angle(data, first), b = routes_by_angle(data, second);
  const int na = static_cast<int>(a.size()), nb = static_cast<int>(b.size());
  if (na == 0 || nb == 0) {
    child.routes = first.routes;
    child.evaluate(data, penalty);
    return;
  }
  const int moved = 1 + random.below(std::min(na, nb));
  const int start_a = random.below(na);
  const std::size_t customers = static_cast<std::size_t>(data.problem.n) + 1;
  std::vector<char> in_run_a(customers, 0), in_run_b(customers, 0);
  for (int k = 0; k < moved; ++k) {
    for (const int c : *a[static_cast<std::size_t>((start_a + k) % na)]) in_run_a[static_cast<std::size_t>(c)] = 1;
  }
  // The run of `second` sharing the most customers with `first`'s run (the first such, circularly).
  std::vector<int> shared(static_cast<std::size_t>(nb), 0);
  for (int r = 0; r < nb; ++r) {
    for (const int c : *b[static_cast<std::size_t>(r)]) shared[static_cast<std::size_t>(r)] += in_run_a[static_cast<std::size_t>(c)];
  }
  int start_b = 0, most = -1;
  for (int s = 0; s < nb; ++s) {
    int sum = 0;
    for (int k = 0; k < moved; ++k) sum += shared[static_cast<std::size_t>((s + k) % nb)];
    if (sum > most) {
      most = sum;
      start_b = s;
    }
  }
  std::vector<const std::vector<int>*> run_b, others_a;
  for (int k = 0; k < moved; ++k) run_b.push_back(b[static_cast<std::size_t>((start_b + k) % nb)]);
  for (int k = moved; k < na; ++k) others_a.push_back(a[static_cast<std::size_t>((start_a + k) % na)]);
  for (const auto* route : run_b) {
    for (const int c : *route) in_run_b[static_cast<std::size_t>(c)] = 1;
  }
  std::vector<int> missing;  // in `first`'s run, not in `second`'s: neither child has them yet
  for (int c = 1; c <= data.problem.n; ++c) {
    if (in_run_a[static_cast<std::size_t>(c)] && !in_run_b[static_cast<std::size_t>(c)]) missing.push_back(c);
  }
  auto keep = [](const std::vector<int>& route, auto&& wanted) {
    std::vector<int> out;
    for (const int c : route) {
      if (wanted(c)) out.push_back(c);
    }
    return out;
  };
  // Removing customers from a route keeps its B order, so both children keep it.
  HgsIndividual second_run_whole, first_others_whole;
  for (const auto* route : others_a) {
    second_run_whole.routes.push_back(keep(*route, [&](int c) { return !in_run_b[static_cast<std::size_t>(c)]; }));
    first_others_whole.routes.push_back(*route);
  }
  for (const auto* route : run_b) {
    second_run_whole.routes.push_back(*route);
    first_others_whole.routes.push_back(keep(*route, [&](int c) { return static_cast<bool>(in_run_a[static_cast<std::size_t>(c)]); }));
  }
  for (HgsIndividual* candidate : {&second_run_whole, &first_others_whole}) {
    auto& routes = candidate->routes;
    routes.erase(std::remove_if(routes.begin(), routes.end(), [](const auto& r) { return r.empty(); }), routes.end());
    insert_cheapest(data, routes, missing, penalty);
    candidate->evaluate(data, penalty);
  }
  child = first_others_whole.penalised < second_run_whole.penalised ? std::move(first_others_whole) : std::move(second_run_whole);
}

}  // namespace nco::solver
