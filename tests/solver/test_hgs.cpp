// The hybrid genetic search (src/solver/hgs*.{h,cpp}): Split against every cutting of a giant
// tour, the local search's outputs against exhaustive neighbourhoods (CVRP, and the variants with
// open routes, a length limit, time windows and RouteFinder's backhauls, mixed ones included), the
// mixed backhauls' load peak against the judge, the broken-pairs distance, the judge's
// last word near the capacity, and the search's determinism, dispatch and guarantees.
#include <catch2/catch.hpp>

#include <torch/types.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>

#include "core/error.h"
#include "solver/hgs.h"
#include "solver/hgs_crossover.h"
#include "solver/hgs_individual.h"
#include "solver/hgs_local_search.h"
#include "solver/hgs_split.h"
#include "solver/search.h"
#include "support/solver_sets.h"

using namespace nco;
using namespace nco::solver;
using namespace nco::test;

namespace {

/// The reference time warp of a route, walked visit by visit (independent of HGS's joined
/// summaries): arriving after a window's end, the vehicle is taken back to that end and the
/// lateness counted; it waits for a window's start, serves, and returns (unless open) by the
/// depot's end, or counts that lateness.
double walked_warp(const HgsData& data, const std::vector<int>& route) {
  double time = 0.0, warp = 0.0;
  int previous = 0;
  for (const int c : route) {
    const auto k = static_cast<std::size_t>(c);
    double arrival = time + data.travel(previous, c);
    if (arrival > data.window_end[k]) {
      warp += arrival - data.window_end[k];
      arrival = data.window_end[k];
    }
    time = std::max(arrival, data.window_start[k]) + data.service[k];
    previous = c;
  }
  if (!data.open && previous != 0) warp += std::max(0.0, time + data.travel(previous, 0) - data.window_end[0]);
  return warp;
}

/// The load peak of a route under mixed backhauls, walked visit by visit (independent of the
/// joined summaries): each delivery's amount plus what the vehicle collected before it.
double walked_peak(const HgsData& data, const std::vector<int>& route) {
  double collected = 0.0, peak = 0.0;
  for (const int c : route) {
    const auto k = static_cast<std::size_t>(c);
    if (data.demand[k] > 0) peak = std::max(peak, data.demand[k] + collected);
    collected += data.pickup[k];
  }
  return peak;
}

/// A non-empty route's totals, length, time warp and load peak, walked from scratch.
RouteLoad walked_load(const HgsData& data, const std::vector<int>& route) {
  RouteLoad load;
  int previous = 0;
  for (const int c : route) {
    load.length += data.leg(previous, c);
    load.linehaul += data.demand[static_cast<std::size_t>(c)];
    load.backhaul += data.pickup[static_cast<std::size_t>(c)];
    previous = c;
  }
  load.length += data.leg(previous, 0);
  load.warp = data.has_tw ? walked_warp(data, route) : 0.0;
  load.peak = data.mixed ? walked_peak(data, route) : 0.0;
  return load;
}

/// A solution's cost at a penalty, from scratch (a route the judge refuses within HGS's slack
/// counts as HgsData::route_excess says).
double penalised_cost(const HgsData& data, const std::vector<std::vector<int>>& routes, double penalty) {
  double total = 0.0;
  for (const auto& route : routes) {
    if (route.empty()) continue;
    const RouteLoad load = walked_load(data, route);
    total += load.length + penalty * data.route_excess(route, load) + penalty * load.warp;
  }
  return total;
}

bool keeps_order(const HgsData& data, const std::vector<std::vector<int>>& routes) {
  return std::all_of(routes.begin(), routes.end(), [&](const auto& r) { return data.keeps_order(r); });
}

/// The variants HGS serves beyond the CVRP, with the protocol whose rules they follow.
const std::vector<std::pair<Protocol, const char*>>& extended_variants() {
  static const std::vector<std::pair<Protocol, const char*>> variants = {
      {Protocol::RouteFinder, "VRPB"}, {Protocol::RouteFinder, "OVRPBL"}, {Protocol::RouteFinder, "VRPBL"},
      {Protocol::RouteFinder, "OVRP"}, {Protocol::Mvmoe, "VRPL"},         {Protocol::Mvmoe, "OVRPL"},
      {Protocol::RouteFinder, "VRPTW"}, {Protocol::RouteFinder, "VRPBTW"}, {Protocol::RouteFinder, "OVRPBLTW"},
      {Protocol::Mvmoe, "VRPLTW"},      {Protocol::RouteFinder, "VRPMB"},  {Protocol::RouteFinder, "OVRPMBL"},
      {Protocol::RouteFinder, "VRPMBTW"}};
  return variants;
}

/// Instance `i` of `g`, with a length limit (where the variant has one) that many routes of two or
/// more customers exceed, so the search's pricing of lengths is exercised: 1.3 times the longest
/// single-customer route (generated limits rarely bind on a few customers).
Problem tight_problem(const Generated& g, int64_t i) {
  Problem problem = Problem::from_set(g.set, i);
  if (problem.variant.limit) {
    float longest = 0.0f;
    for (int c = 1; c <= problem.n; ++c) {
      longest = std::max(longest, problem.d(0, c) + (problem.variant.open ? 0.0f : problem.d(c, 0)));
    }
    problem.route_limit = 1.3f * longest;
  }
  return problem;
}

std::vector<int> shuffled_customers(int n, std::mt19937_64& rng) {
  std::vector<int> giant(static_cast<std::size_t>(n));
  std::iota(giant.begin(), giant.end(), 1);
  std::shuffle(giant.begin(), giant.end(), rng);
  return giant;
}

}  // namespace

TEST_CASE("HGS's Split finds the cheapest cutting of a giant tour, each route's deliveries before its pickups under B") {
  std::mt19937_64 rng(3);
  auto cases = extended_variants();
  cases.insert(cases.begin(), {Protocol::Mvmoe, "CVRP"});
  for (const auto& [protocol, name] : cases) {
    const auto g = generate_set(protocol, Variant::parse(name), 11, 3, 7, 20);
    for (int64_t i = 0; i < g.set.num; ++i) {
      const Problem problem = tight_problem(g, i);
      const HgsData data(problem, HgsParameters{});
      for (const double penalty : {0.5, 5.0, 500.0}) {
        HgsIndividual individual;
        individual.giant = shuffled_customers(problem.n, rng);
        split(data, individual, penalty);
        // Every cutting (a bit per gap between consecutive customers), with Split's bound: no route
        // of two or more customers above 1.5 capacities.
        double best = std::numeric_limits<double>::infinity();
        const int gaps = problem.n - 1;
        for (int mask = 0; mask < (1 << gaps); ++mask) {
          std::vector<std::vector<int>> routes{{individual.giant[0]}};
          for (int k = 1; k < problem.n; ++k) {
            if (mask & (1 << (k - 1))) routes.emplace_back();
            routes.back().push_back(individual.giant[static_cast<std::size_t>(k)]);
          }
          bool allowed = true;
          for (auto& route : routes) {
            double linehaul = 0.0, backhaul = 0.0;
            for (const int c : route) {
              linehaul += data.demand[static_cast<std::size_t>(c)];
              backhaul += data.pickup[static_cast<std::size_t>(c)];
            }
            allowed = allowed && (route.size() == 1 || (linehaul <= 1.5 && backhaul <= 1.5));
            // Under B the route serves its deliveries, then its pickups, in the giant tour's
            // order; otherwise (mixed backhauls too) every customer in the tour's order.
            if (!data.ordered) continue;
            std::vector<int> ordered;
            for (const int c : route) if (!data.is_pickup(c)) ordered.push_back(c);
            for (const int c : route) if (data.is_pickup(c)) ordered.push_back(c);
            route = ordered;
          }
          if (allowed) best = std::min(best, penalised_cost(data, routes, penalty));
        }
        INFO(protocol_name(protocol) << " " << name << " instance " << i << ", penalty " << penalty);
        CHECK(individual.penalised == Approx(best).epsilon(1e-12));
        CHECK(penalised_cost(data, individual.routes, penalty) == Approx(best).epsilon(1e-12));
        CHECK(keeps_order(data, individual.routes));
      }
    }
  }
}

TEST_CASE("HGS's local search leaves no improving relocation, swap, 2-opt or 2-opt* when every pair is a neighbour") {
  std::mt19937_64 rng(5);
  int64_t improved_runs = 0;
  auto cases = extended_variants();
  cases.insert(cases.begin(), {{Protocol::Mvmoe, "CVRP"}, {Protocol::RouteFinder, "CVRP"}});
  for (const auto& [protocol, name] : cases) {
    const auto g = generate_set(protocol, Variant::parse(name), 24, 2, 9, 30);
    for (int64_t i = 0; i < g.set.num; ++i) {
      const Problem problem = tight_problem(g, i);
      HgsParameters parameters;
      parameters.granular = problem.n;  // every customer is every customer's neighbour
      const HgsData data(problem, parameters);
      Random random(11 + static_cast<uint64_t>(i));
      HgsLocalSearch search(data, random);
      for (const double penalty : {0.3, 3.0, 300.0}) {
        INFO(protocol_name(protocol) << " " << name << " instance " << i << ", penalty " << penalty);
        HgsIndividual individual;
        individual.giant = shuffled_customers(problem.n, rng);
        split(data, individual, penalty);
        const double before = penalised_cost(data, individual.routes, penalty);
        search.run(individual, penalty, penalty);
        const auto& routes = individual.routes;
        const double after = penalised_cost(data, routes, penalty);
        CHECK(after <= before + 1e-12);
        CHECK(individual.penalised == Approx(after).epsilon(1e-12));
        CHECK(keeps_order(data, routes));
        improved_runs += after < before - 1e-9;
        // Every customer exactly once; the giant tour holds the same customers.
        std::vector<int> seen;
        for (const auto& route : routes) seen.insert(seen.end(), route.begin(), route.end());
        std::sort(seen.begin(), seen.end());
        std::vector<int> all(static_cast<std::size_t>(problem.n));
        std::iota(all.begin(), all.end(), 1);
        REQUIRE(seen == all);
        std::vector<int> giant = individual.giant;
        std::sort(giant.begin(), giant.end());
        CHECK(giant == all);

        int found = 0;
        std::string first_found;  // the first improving neighbour, for the failure message
        // Neighbours HGS may not reach: a delivery after a pickup, or a changed route that the
        // judge refuses within HGS's slack (an exact fit: the move is undone, not priced).
        auto reachable = [&](const std::vector<std::vector<int>>& changed) {
          if (!keeps_order(data, changed)) return false;
          for (const auto& route : changed) {
            if (route.empty() || std::find(routes.begin(), routes.end(), route) != routes.end()) continue;
            const RouteLoad load = data.measure(route);
            if (data.excess(load) == 0.0 && data.route_excess(route, load) > 0.0) return false;
          }
          return true;
        };
        auto gains = [&](const std::vector<std::vector<int>>& changed) {
          const bool better = reachable(changed) && penalised_cost(data, changed, penalty) < after - 1e-9;
          if (better && first_found.empty()) {
            first_found = "from";
            for (const auto& r : routes) {
              for (const int c : r) first_found += " " + std::to_string(c);
              first_found += " |";
            }
            first_found += " to";
            for (const auto& r : changed) {
              for (const int c : r) first_found += " " + std::to_string(c);
              first_found += " |";
            }
          }
          return better;
        };
        const int count = static_cast<int>(routes.size());
        for (int a = 0; a < count && found == 0; ++a) {
          for (int ia = 0; ia < static_cast<int>(routes[static_cast<std::size_t>(a)].size()); ++ia) {
            // Relocate one customer anywhere, including a route of its own.
            for (int b = 0; b <= count; ++b) {
              auto changed = routes;
              const int u = changed[static_cast<std::size_t>(a)][static_cast<std::size_t>(ia)];
              changed[static_cast<std::size_t>(a)].erase(changed[static_cast<std::size_t>(a)].begin() + ia);
              if (b == count) changed.emplace_back();
              auto& into = changed[static_cast<std::size_t>(b)];
              for (int p = 0; p <= static_cast<int>(into.size()); ++p) {
                auto placed = changed;
                auto& target = placed[static_cast<std::size_t>(b)];
                target.insert(target.begin() + p, u);
                found += gains(placed);
              }
            }
            // Swap with any other customer.
            for (int b = 0; b < count; ++b) {
              for (int ib = 0; ib < static_cast<int>(routes[static_cast<std::size_t>(b)].size()); ++ib) {
                auto changed = routes;
                std::swap(changed[static_cast<std::size_t>(a)][static_cast<std::size_t>(ia)],
                          changed[static_cast<std::size_t>(b)][static_cast<std::size_t>(ib)]);
                found += gains(changed);
              }
            }
          }
          const auto& ra = routes[static_cast<std::size_t>(a)];
          const int sa = static_cast<int>(ra.size());
          // 2-opt: reverse any stretch of a route.
          for (int s = 0; s < sa; ++s) {
            for (int e = s + 1; e < sa; ++e) {
              auto changed = routes;
              auto& r = changed[static_cast<std::size_t>(a)];
              std::reverse(r.begin() + s, r.begin() + e + 1);
              found += gains(changed);
            }
          }
          // 2-opt*: cut two routes, the first after one of its customers (u), the second anywhere
          // (after v or its depot), and join the pieces crosswise, either way round.
          for (int b = 0; b < count; ++b) {
            if (b == a) continue;
            const auto& rb = routes[static_cast<std::size_t>(b)];
            for (int ca = 1; ca <= sa; ++ca) {
              for (int cb = 0; cb <= static_cast<int>(rb.size()); ++cb) {
                auto changed = routes;
                std::vector<int> one(ra.begin(), ra.begin() + ca), two(rb.begin(), rb.begin() + cb);
                one.insert(one.end(), rb.begin() + cb, rb.end());
                two.insert(two.end(), ra.begin() + ca, ra.end());
                changed[static_cast<std::size_t>(a)] = one;
                changed[static_cast<std::size_t>(b)] = two;
                found += gains(changed);
                std::vector<int> three(ra.begin(), ra.begin() + ca), four(ra.rbegin(), ra.rend() - ca);
                three.insert(three.end(), rb.rend() - cb, rb.rend());
                four.insert(four.end(), rb.begin() + cb, rb.end());
                changed[static_cast<std::size_t>(a)] = three;
                changed[static_cast<std::size_t>(b)] = four;
                found += gains(changed);
              }
            }
          }
        }
        INFO(first_found);
        CHECK(found == 0);
      }
    }
  }
  CHECK(improved_runs > 10);  // the search did work, or the optimality checks say nothing
}

TEST_CASE("broken-pairs distance: 0 for the same routes either way round, the share of changed neighbours otherwise") {
  const auto g = generate_set(Protocol::Mvmoe, Variant::parse("CVRP"), 4, 1, 13, 40);
  const Problem problem = Problem::from_set(g.set, 0);
  const HgsData data(problem, HgsParameters{});
  auto individual = [&](std::vector<std::vector<int>> routes) {
    HgsIndividual out;
    out.routes = std::move(routes);
    out.evaluate(data, 1.0);
    return out;
  };
  const auto a = individual({{1, 2}, {3, 4}});
  CHECK(broken_pairs_distance(a, a, 4) == 0.0);
  CHECK(broken_pairs_distance(a, individual({{2, 1}, {4, 3}}), 4) == 0.0);
  // 1 and 3 lose their successor (2, 4); 2 and 4 keep the depot beside them.
  CHECK(broken_pairs_distance(a, individual({{1, 3}, {2, 4}}), 4) == Approx(0.5));
}

TEST_CASE("HGS takes no route for feasible that the judge refuses, even within its own slack") {
  auto g = generate_set(Protocol::RouteFinder, Variant::parse("CVRP"), 6, 1, 17, 30);
  Problem problem = Problem::from_set(g.set, 0);
  // 0.5 + 0.5000004: within HGS's 1e-6 of slack, above RouteFinder's strict float32 capacity.
  problem.linehaul[1] = 0.5f;
  problem.linehaul[2] = 0.5000004f;
  problem.demand[1] = problem.linehaul[1];
  problem.demand[2] = problem.linehaul[2];
  const HgsData data(problem, HgsParameters{});
  HgsIndividual individual;
  individual.routes = {{1, 2}, {3}, {4}, {5}, {6}};
  individual.evaluate(data, 1.0);
  CHECK_FALSE(RouteRules(problem).route_feasible(individual.routes[0].data(), 2));
  CHECK_FALSE(individual.feasible);
  CHECK(individual.excess > 0.0);
  individual.routes = {{1}, {2}, {3}, {4}, {5}, {6}};
  individual.evaluate(data, 1.0);
  CHECK(individual.feasible);
}

TEST_CASE("the method registry: auto picks HGS wherever it applies, HGS refuses the variants it does not serve, names are checked") {
  const auto cvrp = generate_set(Protocol::Mvmoe, Variant::parse("CVRP"), 15, 1, 19, 30);
  SearchOptions options;
  options.iterations = 20;
  CHECK(search(Problem::from_set(cvrp.set, 0), options).method == Method::Hgs);
  for (const auto& [protocol, name] : extended_variants()) {
    const auto g = generate_set(protocol, Variant::parse(name), 15, 1, 19, 30);
    INFO(protocol_name(protocol) << " " << name);
    options.method = Method::Auto;
    CHECK(search(Problem::from_set(g.set, 0), options).method == Method::Hgs);
    options.method = Method::Hgs;
    CHECK(search(Problem::from_set(g.set, 0), options).method == Method::Hgs);
  }
  // No size in the rule (open routes with windows at N <= 50 went to SISR before HGS's repair
  // escalated): every time-window form at N = 50, where HGS applies, runs HGS.
  options.iterations = 2;
  for (const char* name : {"OVRPTW", "OVRPBLTW", "OVRPMBTW", "OVRPMBLTW", "VRPMBTW", "VRPTW"}) {
    INFO(name);
    options.method = Method::Auto;
    const Problem problem = Problem::from_set(generate_set(Protocol::RouteFinder, Variant::parse(name), 50, 1, 19, 30).set, 0);
    CHECK(HgsData::applies(problem));
    CHECK(search(problem, options).method == Method::Hgs);
  }
  options.iterations = 20;
  const std::vector<std::pair<Protocol, const char*>> refused = {
      {Protocol::Mvmoe, "VRPB"}, {Protocol::Mvmoe, "OVRPBTW"}, {Protocol::Mvmoe, "VRPBLTW"}};
  for (const auto& [protocol, name] : refused) {
    const auto g = generate_set(protocol, Variant::parse(name), 15, 1, 19, 30);
    INFO(protocol_name(protocol) << " " << name);
    options.method = Method::Auto;
    CHECK(search(Problem::from_set(g.set, 0), options).method == Method::Sisr);
    options.method = Method::Hgs;
    CHECK_THROWS_WITH(search(Problem::from_set(g.set, 0), options), Catch::Contains("use the SISR method"));
  }
  options.method = Method::Sisr;
  CHECK(search(Problem::from_set(cvrp.set, 0), options).method == Method::Sisr);
  CHECK(parse_method("hgs") == Method::Hgs);
  CHECK_THROWS_WITH(parse_method("ga"), Catch::Contains("one of: auto, sisr, hgs"));
  for (const auto& entry : method_registry()) CHECK(parse_method(entry.name) == entry.method);
}

TEST_CASE("HGS is deterministic for a seed and an iteration budget, and never worse than its start") {
  auto cases = extended_variants();
  cases.insert(cases.begin(), {Protocol::Mvmoe, "CVRP"});
  for (const auto& [protocol, name] : cases) {
    const int64_t instances = std::string(name) == "CVRP" ? 3 : 1;
    const auto g = generate_set(protocol, Variant::parse(name), 40, instances, 23, 40);
    for (int64_t i = 0; i < g.set.num; ++i) {
      const Problem problem = tight_problem(g, i);
      INFO(protocol_name(protocol) << " " << name << " instance " << i);
      SearchOptions options;
      options.method = Method::Hgs;
      options.iterations = 150;
      options.seed = 4;
      const SearchResult one = search(problem, options);
      const SearchResult two = search(problem, options);
      CHECK(one.best.routes == two.best.routes);
      CHECK(one.iterations == 150);
      CHECK(tour_feasible(problem, one.best.tour(problem)));
      // From a good start (SISR's), a short HGS run keeps it or finds better.
      SearchOptions sisr;
      sisr.method = Method::Sisr;
      sisr.iterations = 3000;
      const Solution start = search(problem, sisr).best;
      options.iterations = 5;
      const SearchResult improved = search(problem, options, &start);
      CHECK(improved.best.cost <= start.cost);
      CHECK(tour_feasible(problem, improved.best.tour(problem)));
    }
  }
}



TEST_CASE("HGS's restarts: restart_after is the offspring without a new best, the best so far is kept") {
  const auto g = generate_set(Protocol::RouteFinder, Variant::parse("VRPTW"), 40, 1, 29, 40);
  const Problem problem = tight_problem(g, 0);
  SearchOptions options;
  options.method = Method::Hgs;
  options.iterations = 200;
  options.seed = 3;
  const SearchResult plain = search(problem, options);
  // A restart needs restart_after idle offspring in a row: within 200 iterations none of these can
  // restart, so they are the default search.
  CHECK(plain.restarts == 0);
  options.restart_after = 200;
  CHECK(search(problem, options).best.routes == plain.best.routes);
  // Restarting after every 5 idle offspring: restarts happen (at most one per 5 offspring), still
  // deterministically, and the answer is the best of all the populations (a feasible solution
  // whatever the last one holds).
  options.restart_after = 5;
  const SearchResult restarting = search(problem, options);
  CHECK(restarting.iterations == 200);
  CHECK(restarting.restarts > 0);
  CHECK(restarting.restarts <= 200 / 5);
  CHECK(search(problem, options).best.routes == restarting.best.routes);
  CHECK(tour_feasible(problem, restarting.best.tour(problem)));
  options.restart_after = 0;
  CHECK_THROWS_AS(search(problem, options), ConfigError);
}

TEST_CASE("HGS without a feasible individual answers with SISR's greedy construction, not a vehicle per customer") {
  // A time limit too short to seed a single giant tour leaves the population without a feasible
  // individual: the answer must then be the construction, exactly (no time to improve it).
  for (const auto& [protocol, name] : extended_variants()) {
    const auto g = generate_set(protocol, Variant::parse(name), 30, 1, 31, 30);
    const Problem problem = tight_problem(g, 0);
    INFO(protocol_name(protocol) << " " << name);
    SearchOptions options;
    options.time_limit = 1e-9;
    options.seed = 7;
    options.method = Method::Hgs;
    const SearchResult hgs = search(problem, options);
    options.method = Method::Sisr;
    const SearchResult construction = search(problem, options);
    CHECK(hgs.stopped_by_time);
    CHECK(construction.iterations == 0);
    CHECK(hgs.best.routes == construction.best.routes);
    CHECK(hgs.best.routes.size() < static_cast<std::size_t>(problem.n));
    CHECK(tour_feasible(problem, hgs.best.tour(problem)));
  }
}

TEST_CASE("HGS's time warp: the lateness forgiven at each window and at the depot, waiting where early") {
  const auto g = generate_set(Protocol::RouteFinder, Variant::parse("VRPTW"), 3, 1, 29, 30);
  Problem problem = Problem::from_set(g.set, 0);
  // Customer 1 opens late (the vehicle waits), customer 2 closes before the vehicle can get there,
  // and the depot closes before the vehicle is back.
  const double d01 = problem.d(0, 1), d12 = problem.d(1, 2), d20 = problem.d(2, 0);
  problem.tw_start[1] = static_cast<float>(d01 + 0.5);
  problem.tw_end[1] = 10.0f;
  problem.service[1] = 0.25f;
  problem.tw_start[2] = 0.0f;
  problem.tw_end[2] = 0.5f;
  problem.service[2] = 0.125f;
  problem.tw_end[0] = 1.0f;
  const HgsData data(problem, HgsParameters{});
  const double at_2 = static_cast<double>(problem.tw_start[1]) + 0.25 + d12;  // after waiting and serving at 1
  const double warp_2 = at_2 - 0.5;                                            // taken back to 2's end
  const double back = 0.5 + 0.125 + d20;
  REQUIRE(warp_2 > 0.0);
  REQUIRE(back > 1.0);
  CHECK(data.warp_of({1, 2}) == Approx(warp_2 + (back - 1.0)).epsilon(1e-12));
  CHECK(walked_warp(data, {1, 2}) == Approx(warp_2 + (back - 1.0)).epsilon(1e-12));
  // On time everywhere: no warp; the judge agrees that the route keeps its windows.
  problem.tw_end[2] = 100.0f;
  problem.tw_end[0] = 100.0f;
  const HgsData relaxed(problem, HgsParameters{});
  CHECK(relaxed.warp_of({1, 2}) == 0.0);
  CHECK(relaxed.rules.route_feasible(std::vector<int>{1, 2}.data(), 2) == (relaxed.measure({1, 2}).linehaul <= 1.0));
}

TEST_CASE("HGS's repair raises the penalty a hundredfold where tenfold leaves a little time warp") {
  // Two customers 0.2 apart, each 1 from the depot, both opening at 1 (RouteFinder's rules refuse
  // an arrival at a window's end, so the windows close a little later). Customer 1 closes at 1.01
  // and customer 2 at 1.15: after 1 the vehicle is 0.05 late at 2, after 2 it is 0.19 late at 1.
  // One route costs 2.2 + 0.05 x the price of warp, two routes 4: at ten times a price of 1 the
  // late route is cheaper (2.7), at a hundred times the two on-time routes are (4 against 7.2).
  Problem problem = two_windowed_customers(1.01f, 1.15f, 0.25f);
  const HgsData data(problem, HgsParameters{});
  const Penalty price(1.0);
  HgsIndividual late;
  late.routes = {{1, 2}};
  late.evaluate(data, price);
  REQUIRE_FALSE(late.feasible);
  REQUIRE(late.warp == Approx(0.05).margin(1e-6));

  Random random(3);
  HgsLocalSearch search(data, random);
  HgsIndividual once = late;  // the repair before: one search at ten times the price
  search.run(once, price * 10.0, price);
  CHECK_FALSE(once.feasible);
  CHECK(once.routes.size() == 1);

  HgsIndividual repaired = late;
  CHECK(search.repair(repaired, price));
  CHECK(repaired.feasible);
  CHECK(repaired.routes.size() == 2);
  CHECK(repaired.distance == Approx(4.0).margin(1e-6));
  CHECK(repaired.penalised == repaired.distance);

  // Where tenfold is enough, the repair stops there: with customer 2 closing at 1.005 the shared
  // route is at least 0.19 late either way round, which costs 1.9 at ten times the price: 4.1
  // against the two routes' 4.
  problem.tw_end[2] = 1.005f;
  const HgsData tight(problem, HgsParameters{});
  HgsLocalSearch tight_search(tight, random);
  HgsIndividual very_late;
  very_late.routes = {{1, 2}};
  very_late.evaluate(tight, price);
  REQUIRE_FALSE(very_late.feasible);
  HgsIndividual tenfold = very_late;
  tight_search.run(tenfold, price * 10.0, price);
  CHECK(tenfold.feasible);
  CHECK(tight_search.repair(very_late, price));
  CHECK(very_late.routes.size() == 2);
}

TEST_CASE("time-warp summaries: any grouping of a route's visits into joined pieces gives its walked time warp") {
  std::mt19937_64 rng(11);
  for (const char* name : {"VRPTW", "OVRPTW"}) {
    const auto g = generate_set(Protocol::RouteFinder, Variant::parse(name), 12, 4, 13, 30);
    for (int64_t i = 0; i < g.set.num; ++i) {
      Problem problem = Problem::from_set(g.set, i);
      // Narrow every window about a random time so that visits both wait and warp.
      std::uniform_real_distribution<float> unit(0.0f, 1.0f);
      for (int c = 1; c <= problem.n; ++c) {
        const float centre = unit(rng) * problem.tw_end[0];
        problem.tw_start[static_cast<std::size_t>(c)] = std::max(0.0f, centre - 0.05f);
        problem.tw_end[static_cast<std::size_t>(c)] = centre + 0.05f;
      }
      const HgsData data(problem, HgsParameters{});
      int warped = 0;
      for (int trial = 0; trial < 50; ++trial) {
        std::vector<int> route = shuffled_customers(problem.n, rng);
        route.resize(1 + rng() % route.size());
        const double walked = walked_warp(data, route);
        warped += walked > 0.0;
        // Random cuts, each piece summarised visit by visit, then the pieces joined left to right
        // or right to left (the join is associative).
        std::vector<RouteSegment> pieces;
        for (std::size_t k = 0; k < route.size(); ++k) {
          const RouteSegment one = data.visit(route[k]);
          if (k == 0 || rng() % 3 == 0) {
            pieces.push_back(one);
          } else {
            pieces.back() = RouteSegment::join(pieces.back(), one, data.travel(route[k - 1], route[k]));
          }
        }
        RouteSegment left = pieces.front(), right = pieces.back();
        for (std::size_t k = 1; k < pieces.size(); ++k) {
          left = RouteSegment::join(left, pieces[k], data.travel(left.last, pieces[k].first));
          const RouteSegment& before = pieces[pieces.size() - 1 - k];
          right = RouteSegment::join(before, right, data.travel(before.last, right.first));
        }
        INFO(name << " instance " << i << " trial " << trial);
        // Every quantity is at most `scale` (the horizon plus all travel and service); each of the
        // walk's and the joins' few roundings per visit costs half an ulp of it.
        double scale = data.window_end[0] + data.travel(route.back(), 0);
        for (std::size_t k = 0; k < route.size(); ++k) {
          scale += data.travel(k == 0 ? 0 : route[k - 1], route[k]) + data.service[static_cast<std::size_t>(route[k])];
        }
        const double tolerance = 16 * std::numeric_limits<double>::epsilon() * scale * static_cast<double>(route.size());
        CHECK(std::abs(data.warp_from_depot(left) - walked) <= tolerance);
        CHECK(std::abs(data.warp_from_depot(right) - walked) <= tolerance);
      }
      CHECK(warped > 10);  // the narrowed windows bind
    }
  }
}

TEST_CASE("SREX: every customer once, the B order kept, a parent crossed with itself unchanged, whole routes of the second") {
  std::mt19937_64 rng(17);
  Random random(3);
  for (const auto& [protocol, name] : {std::pair{Protocol::RouteFinder, "VRPBTW"}, std::pair{Protocol::RouteFinder, "OVRPBLTW"},
                                       std::pair{Protocol::Mvmoe, "VRPTW"}}) {
    const auto g = generate_set(protocol, Variant::parse(name), 30, 2, 31, 30);
    for (int64_t i = 0; i < g.set.num; ++i) {
      const Problem problem = Problem::from_set(g.set, i);
      const HgsData data(problem, HgsParameters{});
      auto parent = [&] {
        HgsIndividual p;
        p.giant = shuffled_customers(problem.n, rng);
        split(data, p, 1.0);
        return p;
      };
      int inherited = 0;
      for (int trial = 0; trial < 40; ++trial) {
        const HgsIndividual first = parent(), second = parent();
        HgsIndividual child;
        selective_route_exchange(data, first, second, child, random, 1.0);
        INFO(protocol_name(protocol) << " " << name << " instance " << i << " trial " << trial);
        std::vector<int> seen(static_cast<std::size_t>(problem.n) + 1, 0);
        for (const auto& route : child.routes) {
          for (const int c : route) ++seen[static_cast<std::size_t>(c)];
        }
        CHECK(std::count(seen.begin() + 1, seen.end(), 1) == problem.n);
        CHECK(keeps_order(data, child.routes));
        CHECK(child.penalised == Approx(penalised_cost(data, child.routes, 1.0)).epsilon(1e-12));
        // Some route of the second parent, not in the first, arrives whole.
        for (const auto& route : second.routes) {
          const bool in_child = std::find(child.routes.begin(), child.routes.end(), route) != child.routes.end();
          const bool in_first = std::find(first.routes.begin(), first.routes.end(), route) != first.routes.end();
          inherited += in_child && !in_first;
        }
        // Crossed with itself, a parent comes back as the same routes.
        HgsIndividual same;
        selective_route_exchange(data, first, first, same, random, 1.0);
        auto sorted = [](std::vector<std::vector<int>> routes) {
          std::sort(routes.begin(), routes.end());
          return routes;
        };
        CHECK(sorted(same.routes) == sorted(first.routes));
      }
      CHECK(inherited > 0);
    }
  }
}

TEST_CASE("mixed backhauls' load peak: joined summaries give the walked peak, and its excess is what the judge refuses") {
  std::mt19937_64 rng(19);
  int only_peak = 0, accepted = 0, routes = 0;
  for (const char* name : {"VRPMB", "OVRPMB"}) {
    // Capacity 12 against demands of 1-9: two or three customers fill a vehicle, so random
    // routes are over the peak, over a total, or within every bound, each often.
    const auto g = generate_set(Protocol::RouteFinder, Variant::parse(name), 30, 4, 31, 12);
    for (int64_t i = 0; i < g.set.num; ++i) {
      const Problem problem = Problem::from_set(g.set, i);
      const HgsData data(problem, HgsParameters{});
      REQUIRE(data.mixed);
      REQUIRE(data.sequenced);
      REQUIRE_FALSE(data.ordered);
      for (int trial = 0; trial < 200; ++trial) {
        std::vector<int> route = shuffled_customers(problem.n, rng);
        route.resize(1 + rng() % 5);
        // Every other route collects first, where the peak binds (a fifth of the customers collect).
        if (trial % 2 == 0) std::stable_partition(route.begin(), route.end(), [&](int c) { return data.is_pickup(c); });
        const double walked = walked_peak(data, route);
        // Random cuts joined left to right and right to left (the join is associative).
        std::vector<RouteSegment> pieces;
        for (std::size_t k = 0; k < route.size(); ++k) {
          const RouteSegment one = data.visit(route[k]);
          if (k == 0 || rng() % 2 == 0) {
            pieces.push_back(one);
          } else {
            pieces.back() = RouteSegment::join(pieces.back(), one, data.travel(route[k - 1], route[k]));
          }
        }
        RouteSegment left = pieces.front(), right = pieces.back();
        for (std::size_t k = 1; k < pieces.size(); ++k) {
          left = RouteSegment::join(left, pieces[k], 0.0);
          right = RouteSegment::join(pieces[pieces.size() - 1 - k], right, 0.0);
        }
        INFO(name << " instance " << i << " trial " << trial);
        // Sums of at most five float32 fractions in double, grouped differently: within a few
        // ulps of the walk's (-inf, no delivery, reads as 0).
        CHECK(std::max(0.0, left.peak) == Approx(walked).epsilon(1e-12));
        CHECK(std::max(0.0, right.peak) == Approx(walked).epsilon(1e-12));
        CHECK(data.measure(route).peak == Approx(walked).epsilon(1e-12));
        // HGS's excess against the judge (integer demands over capacity 12: every sum is a whole
        // number of twelfths, far from HGS's 1e-6 of slack unless it is an exact fit, where the
        // judge decides and route_excess follows it).
        const RouteLoad load = data.measure(route);
        const bool judge = data.rules.route_feasible(route.data(), static_cast<int>(route.size()));
        CHECK((data.route_excess(route, load) == 0.0) == judge);
        only_peak += !judge && HgsData::excess(load.linehaul) == 0.0 && HgsData::excess(load.backhaul) == 0.0 &&
                     HgsData::excess(load.peak) > 0.0;
        accepted += judge;
        ++routes;
      }
    }
  }
  // Routes refused for the peak alone (the rule is exercised) and routes accepted.
  CHECK(only_peak >= 10);
  CHECK(accepted >= routes / 10);
}

TEST_CASE("SREX's repair puts each missing customer where the whole solution's penalised cost grows least") {
  // The reference prices every candidate solution from scratch: the walked time warp and load
  // peak, the loads' and length's excess, each at its own price.
  auto solution_cost = [](const HgsData& data, const std::vector<std::vector<int>>& routes, Penalty penalty) {
    double total = 0.0;
    for (const auto& route : routes) {
      if (route.empty()) continue;
      const RouteLoad load = walked_load(data, route);  // no judge's word: the repair prices excess alone
      total += load.length + penalty.load * data.excess(load) + penalty.warp * load.warp;
    }
    return total;
  };
  std::mt19937_64 rng(23);
  int with_excess = 0;
  for (const char* name : {"VRPTW", "VRPBTW", "VRPMBTW", "OVRPBLTW", "VRPMB", "VRPL"}) {
    const auto g = generate_set(Protocol::RouteFinder, Variant::parse(name), 14, 3, 41, 20);
    for (int64_t i = 0; i < g.set.num; ++i) {
      const Problem problem = tight_problem(g, i);
      const HgsData data(problem, HgsParameters{});
      for (const Penalty penalty : {Penalty{3.0, 0.7}, Penalty{0.1, 50.0}}) {
        // Routes of a random half of the customers, B-ordered; the other half missing, in random order.
        std::vector<int> customers = shuffled_customers(problem.n, rng);
        const std::vector<int> missing(customers.begin() + problem.n / 2, customers.end());
        std::vector<std::vector<int>> start;
        for (int k = 0; k < problem.n / 2; ++k) {
          if (k % 3 == 0) start.emplace_back();
          start.back().push_back(customers[static_cast<std::size_t>(k)]);
        }
        if (data.ordered) {
          for (auto& route : start) std::stable_partition(route.begin(), route.end(), [&](int c) { return !data.is_pickup(c); });
        }
        std::vector<std::vector<int>> repaired = start;
        insert_cheapest(data, repaired, missing, penalty);
        // The greedy by brute force: a route of its own first, then every route and position in order.
        std::vector<std::vector<int>> expected = start;
        for (const int c : missing) {
          std::vector<std::vector<int>> best = expected;
          best.push_back({c});
          double best_cost = solution_cost(data, best, penalty);
          for (std::size_t r = 0; r < expected.size(); ++r) {
            for (std::size_t p = 0; p <= expected[r].size(); ++p) {
              std::vector<std::vector<int>> candidate = expected;
              candidate[r].insert(candidate[r].begin() + static_cast<std::ptrdiff_t>(p), c);
              if (!data.keeps_order(candidate[r])) continue;
              const double cost = solution_cost(data, candidate, penalty);
              if (cost < best_cost - 1e-9) {
                best_cost = cost;
                best = std::move(candidate);
              }
            }
          }
          expected = std::move(best);
        }
        INFO(name << " instance " << i << ", penalty " << penalty.load << " / " << penalty.warp);
        CHECK(repaired == expected);
        CHECK(solution_cost(data, repaired, penalty) == Approx(solution_cost(data, expected, penalty)).epsilon(1e-12));
        double distance_only = 0.0;
        for (const auto& route : repaired) distance_only += solution_cost(data, {route}, Penalty{0.0, 0.0});
        with_excess += solution_cost(data, repaired, penalty) > distance_only + 1e-9;
      }
    }
  }
  CHECK(with_excess >= 5);  // the penalties take part: some repaired solutions still pay for excess
}
