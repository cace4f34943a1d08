// The classical solver (src/solver): its feasibility judge against the environment on every
// variant of both protocols, exhaustive optima on tiny instances, the env replay of everything
// it returns, determinism, and its errors.
#include <catch2/catch.hpp>

#include <torch/types.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <random>

#include "core/error.h"
#include "envs/checker.h"
#include "envs/env.h"
#include "envs/generator.h"
#include "solver/hgs_individual.h"
#include "solver/route_rules.h"
#include "solver/search.h"
#include "solver/solve_set.h"
#include "support/solver_sets.h"

using namespace nco;
using namespace nco::solver;
using namespace nco::test;

namespace {

/// The methods that serve the problem's variant.
std::vector<Method> methods_for(const Problem& problem) {
  std::vector<Method> methods{Method::Sisr};
  if (HgsData::applies(problem)) methods.push_back(Method::Hgs);
  return methods;
}

/// The optimum by depth-first search over every tour the env's rules allow (its global state:
/// deliveries left decide how an MVMoE vehicle leaves the depot), pruned by the best cost.
double exhaustive_optimum(const Problem& p, std::vector<int>& best_tour) {
  const RouteRules rules(p);
  double best = std::numeric_limits<double>::infinity();
  std::vector<int> tour;
  std::vector<char> visited(static_cast<std::size_t>(p.nodes()), 0);
  int deliveries_left = 0;
  for (int c = 1; c <= p.n; ++c) deliveries_left += p.demand[static_cast<std::size_t>(c)] > 0;
  std::function<void(const VehicleState&, int, double)> extend = [&](const VehicleState& s, int served, double cost) {
    if (cost >= best - 1e-9) return;
    if (served == p.n) {
      if (rules.can_return(s)) {
        const double total = cost + (p.variant.open ? 0.0 : p.d(s.current, 0));
        if (total < best - 1e-9) {
          best = total;
          best_tour = tour;
        }
      }
      return;
    }
    for (int c = 1; c <= p.n; ++c) {
      if (visited[static_cast<std::size_t>(c)] || !rules.can_visit(s, c)) continue;
      VehicleState next = s;
      rules.visit(next, c);
      visited[static_cast<std::size_t>(c)] = 1;
      const bool delivery = p.demand[static_cast<std::size_t>(c)] > 0;
      deliveries_left -= delivery;
      tour.push_back(c);
      extend(next, served + 1, cost + p.d(s.current, c));
      tour.pop_back();
      deliveries_left += delivery;
      visited[static_cast<std::size_t>(c)] = 0;
    }
    if (s.current != 0 && rules.can_return(s)) {
      tour.push_back(0);
      extend(rules.at_depot(deliveries_left > 0), served, cost + (p.variant.open ? 0.0 : p.d(s.current, 0)));
      tour.pop_back();
    }
  };
  extend(rules.at_depot(deliveries_left > 0), 0, 0.0);
  return best;
}

}  // namespace

TEST_CASE("solver distances are the env's float32 distances, bit for bit") {
  for (const Protocol p : {Protocol::Mvmoe, Protocol::RouteFinder}) {
    const auto g = generate_set(p, Variant::parse("CVRP"), 50, 16, 5, 40);
    const auto dist = (g.batch.locs.unsqueeze(2) - g.batch.locs.unsqueeze(1)).norm(2, -1).contiguous();
    int64_t differ = 0;
    for (int64_t i = 0; i < g.set.num; ++i) {
      const Problem problem = Problem::from_set(g.set, i);
      const float* expected = dist[i].data_ptr<float>();
      for (std::size_t k = 0; k < problem.dist.size(); ++k) differ += problem.dist[k] != expected[k];
    }
    CHECK(differ == 0);
  }
}

TEST_CASE("the solver's judge says what the env says, on every variant of both protocols") {
  int64_t feasible_seen = 0, infeasible_seen = 0;
  for (const auto& [protocol, variant] : all_variants()) {
    INFO(label(protocol, variant));
    const auto g = generate_set(protocol, variant, 12, 6, 11, 20);
    std::mt19937_64 rng(3);
    std::vector<std::vector<int>> tours;
    std::vector<int64_t> owner;
    for (int64_t i = 0; i < g.set.num; ++i) {
      const Problem problem = Problem::from_set(g.set, i);
      SearchOptions options;
      options.iterations = 200;
      options.seed = 7 + static_cast<uint64_t>(i);
      const std::vector<int> solved = search(problem, options).best.tour(problem);
      tours.push_back(solved);
      owner.push_back(i);
      // Perturbations of a feasible tour (swaps; often infeasible, sometimes not) and random tours.
      for (int k = 0; k < 12; ++k) {
        std::vector<int> t = solved;
        const auto a = rng() % t.size(), b = rng() % t.size();
        std::swap(t[a], t[b]);
        if (!t.empty() && t.front() != 0 && t.back() != 0 &&
            std::adjacent_find(t.begin(), t.end(), [](int x, int y) { return x == 0 && y == 0; }) == t.end()) {
          tours.push_back(t);
          owner.push_back(i);
        }
      }
      for (int k = 0; k < 4; ++k) {
        std::vector<int> perm(static_cast<std::size_t>(problem.n));
        std::iota(perm.begin(), perm.end(), 1);
        std::shuffle(perm.begin(), perm.end(), rng);
        std::vector<int> t;
        for (std::size_t j = 0; j < perm.size(); ++j) {
          if (j > 0 && rng() % 3 == 0) t.push_back(0);
          t.push_back(perm[j]);
        }
        tours.push_back(t);
        owner.push_back(i);
      }
    }
    std::vector<int64_t> rows(owner.begin(), owner.end());
    const Instance batch = g.batch.slice(0, g.set.num);
    const auto index = torch::tensor(rows, torch::kLong);
    Instance expanded = batch;
    expanded.locs = batch.locs.index_select(0, index);
    for (auto* t : {&expanded.linehaul, &expanded.backhaul, &expanded.tw_start, &expanded.tw_end, &expanded.service,
                    &expanded.route_limit, &expanded.capacity, &expanded.open, &expanded.has_backhaul, &expanded.mixed,
                    &expanded.has_limit, &expanded.has_tw}) {
      *t = t->index_select(0, index);
    }
    const auto records = replay(expanded, tours);
    for (std::size_t k = 0; k < tours.size(); ++k) {
      const Problem problem = Problem::from_set(g.set, owner[k]);
      std::string why;
      const bool judge = tour_feasible(problem, tours[k], &why);
      INFO("tour " << k << " of instance " << owner[k] << ": env " << records[k].rule << " at step " << records[k].step
                   << ", judge " << why);
      REQUIRE(judge == records[k].feasible);
      CHECK(std::abs(tour_cost(problem, tours[k]) - records[k].cost) <= 1e-5 * std::max(1.0, records[k].cost));
      (judge ? feasible_seen : infeasible_seen) += 1;
    }
  }
  // Both verdicts must have been exercised, or the test says nothing.
  CHECK(feasible_seen > 500);
  CHECK(infeasible_seen > 500);
}

TEST_CASE("the latest-arrival bound never refuses what the judge allows, and does refuse, under time windows") {
  // For every suffix of every route of solved instances, vehicles arriving at random times: the
  // judge's walk succeeds only if the arrival is within latest_arrivals() + lateness_margin().
  int64_t allowed_seen = 0, refused_seen = 0;
  std::mt19937_64 rng(5);
  for (const auto& [protocol, variant] : all_variants()) {
    if (!variant.tw) continue;
    INFO(label(protocol, variant));
    const auto g = generate_set(protocol, variant, 12, 4, 17, 20);
    for (int64_t i = 0; i < g.set.num; ++i) {
      const Problem problem = Problem::from_set(g.set, i);
      const RouteRules rules(problem);
      SearchOptions options;
      options.iterations = 200;
      options.seed = 3 + static_cast<uint64_t>(i);
      for (const auto& route : search(problem, options).best.routes) {
        std::vector<double> latest;
        const int count = static_cast<int>(route.size());
        rules.latest_arrivals(route.data(), count, latest);
        REQUIRE(latest.size() == route.size());
        bool has_delivery = false;
        for (const int c : route) has_delivery |= problem.demand[static_cast<std::size_t>(c)] > 0;
        VehicleState before = rules.at_depot(has_delivery);
        for (int k = 0; k < count; ++k) {
          for (int draw = 0; draw < 40; ++draw) {
            VehicleState s = before;
            s.time = static_cast<float>(std::uniform_real_distribution<double>(0.0, problem.tw_end[0])(rng));
            const double arrival = static_cast<double>(s.time) + problem.d(s.current, route[static_cast<std::size_t>(k)]);
            const bool walks = rules.continue_feasible(s, route.data() + k, count - k);
            const bool bound_allows = arrival <= latest[static_cast<std::size_t>(k)] + rules.lateness_margin();
            INFO("route position " << k << ", arrival " << arrival << ", latest " << latest[static_cast<std::size_t>(k)]);
            if (walks) CHECK(bound_allows);
            (bound_allows ? allowed_seen : refused_seen) += 1;
          }
          rules.visit(before, route[static_cast<std::size_t>(k)]);
        }
      }
    }
  }
  CHECK(allowed_seen > 1000);
  CHECK(refused_seen > 1000);
}

TEST_CASE("the insertion test without a walk never allows what the judge refuses, and often decides") {
  // RouteFinder's variants without time windows or mixed backhauls: every customer of every other
  // route of solved instances, at every position of each route; wherever surely_allows says yes,
  // the judge must accept the route with the customer inserted.
  int64_t surely = 0, walked_yes = 0, judged = 0;
  for (const auto& [protocol, variant] : all_variants()) {
    const bool covered = protocol == Protocol::RouteFinder && !variant.tw && !variant.mixed;
    const auto g = generate_set(protocol, variant, 20, 3, 23, 20);
    for (int64_t i = 0; i < g.set.num; ++i) {
      const Problem problem = Problem::from_set(g.set, i);
      const RouteRules rules(problem);
      INFO(label(protocol, variant) << ", instance " << i);
      REQUIRE(rules.has_insertion_test() == covered);
      if (!covered) continue;
      SearchOptions options;
      options.iterations = 300;
      options.seed = 7 + static_cast<uint64_t>(i);
      const auto routes = search(problem, options).best.routes;
      for (const auto& route : routes) {
        const RouteSummary summary = rules.summarize(route.data(), static_cast<int>(route.size()));
        for (const auto& other : routes) {
          if (&other == &route) continue;
          for (const int c : other) {
            for (int pos = 0; pos <= static_cast<int>(route.size()); ++pos) {
              const int a = pos == 0 ? 0 : route[static_cast<std::size_t>(pos - 1)];
              const int b = pos == static_cast<int>(route.size()) ? 0 : route[static_cast<std::size_t>(pos)];
              const double added = static_cast<double>(problem.d(a, c)) +
                                   (b == 0 && problem.variant.open ? 0.0 : static_cast<double>(problem.d(c, b)) - problem.d(a, b));
              std::vector<int> inserted = route;
              inserted.insert(inserted.begin() + pos, c);
              const bool judge = rules.route_feasible(inserted.data(), static_cast<int>(inserted.size()));
              const bool quick = rules.surely_allows(summary, c, pos, added);
              INFO("customer " << c << " at " << pos);
              if (quick) CHECK(judge);
              surely += quick;
              walked_yes += judge && !quick;
              ++judged;
            }
          }
        }
      }
    }
  }
  // Not vacuous: the quick test decides a good share, and leaves the near-limit cases to the walk.
  INFO(surely << " quick yes, " << walked_yes << " judge-only yes of " << judged);
  CHECK(surely > 1000);
  CHECK(walked_yes > 0);
}

TEST_CASE("the solver finds the exhaustive optimum on 8-customer instances of every variant") {
  for (const auto& [protocol, variant] : all_variants()) {
    const auto g = generate_set(protocol, variant, 8, 2, 21, 15);
    for (int64_t i = 0; i < g.set.num; ++i) {
      INFO(label(protocol, variant) << ", instance " << i);
      const Problem problem = Problem::from_set(g.set, i);
      std::vector<int> optimal_tour;
      const double optimum = exhaustive_optimum(problem, optimal_tour);
      REQUIRE(std::isfinite(optimum));
      // Every method that serves the variant (SISR all of them, HGS the capacity-only ones).
      for (const Method method : methods_for(problem)) {
        INFO("method " << method_name(method));
        SearchOptions options;
        options.method = method;
        options.iterations = 3000;
        options.seed = 1;
        const SearchResult found = search(problem, options);
        CHECK(found.method == method);
        const std::vector<int> tour = found.best.tour(problem);
        const auto records = replay(g.batch.slice(i, i + 1).repeat_blocks(2), {tour, optimal_tour});
        CHECK(records[0].feasible);
        CHECK(records[1].feasible);
        CHECK(found.best.cost == Approx(optimum).epsilon(1e-9));
      }
    }
  }
}

TEST_CASE("every solution solve_set returns replays feasible through the env at the cost it reports") {
  for (const auto& [protocol, variant] : all_variants()) {
    const auto g = generate_set(protocol, variant, 20, 4, 31, 30);
    for (const Method method : methods_for(Problem::from_set(g.set, 0))) {
      INFO(label(protocol, variant) << ", method " << method_name(method));
      SetSearch how;
      how.options.method = method;
      how.options.iterations = 300;
      how.jobs = 2;
      const auto results = solve_set(g.set, how);
      std::vector<std::vector<int>> tours;
      for (int64_t i = 0; i < g.set.num; ++i) tours.push_back(results[static_cast<std::size_t>(i)].best.tour(Problem::from_set(g.set, i)));
      const auto records = replay(g.batch, tours);
      for (std::size_t i = 0; i < records.size(); ++i) {
        CHECK(records[i].feasible);
        CHECK(std::abs(records[i].cost - results[i].best.cost) <= 1e-5 * results[i].best.cost);
      }
    }
  }
}

TEST_CASE("solver results depend on the seed and the instance's index only") {
  const auto g = generate_set(Protocol::RouteFinder, Variant::parse("VRPBLTW"), 30, 6, 41, 0);
  SetSearch how;
  how.options.iterations = 400;
  how.jobs = 1;
  const auto one = solve_set(g.set, how);
  how.jobs = 3;
  const auto three = solve_set(g.set, how);
  how.first_index = 2;  // the same instances as if they were a later slice of their file
  const auto shifted = solve_set(g.set.slice(2, 4), how);
  how.first_index = 0;
  how.options.seed = 2;
  const auto reseeded = solve_set(g.set, how);
  int64_t differ = 0;
  for (std::size_t i = 0; i < one.size(); ++i) {
    CHECK(one[i].best.routes == three[i].best.routes);
    CHECK(one[i].best.cost == three[i].best.cost);
    differ += one[i].best.routes != reseeded[i].best.routes;
  }
  for (std::size_t i = 0; i < shifted.size(); ++i) CHECK(shifted[i].best.routes == one[i + 2].best.routes);
  CHECK(differ > 0);
}

TEST_CASE("a search from a given solution never returns a worse one") {
  const auto g = generate_set(Protocol::Mvmoe, Variant::parse("VRPBTW"), 30, 4, 51, 40);
  for (int64_t i = 0; i < g.set.num; ++i) {
    const Problem problem = Problem::from_set(g.set, i);
    SearchOptions quick;
    quick.iterations = 5;
    const Solution start = search(problem, quick).best;
    SearchOptions options;
    options.iterations = 500;
    options.seed = 9;
    const SearchResult r = search(problem, options, &start);
    CHECK(r.best.cost <= start.cost);
    CHECK(tour_feasible(problem, r.best.tour(problem)));
  }
}

TEST_CASE("the solver rejects instances without a solution, budgets of nothing and infeasible starts") {
  auto g = generate_set(Protocol::Mvmoe, Variant::parse("VRPTW"), 10, 1, 61, 20);
  {
    InstanceSet set = g.set;
    set.tw_end[set.node_index(0, 4)] = 0.001f;  // closes before any vehicle can arrive
    set.tw_start[set.node_index(0, 4)] = 0.0f;
    const Problem problem = Problem::from_set(set, 0);
    SearchOptions options;
    options.iterations = 10;
    try {
      search(problem, options);
      FAIL("an unservable customer was accepted");
    } catch (const DataError& e) {
      CHECK_THAT(e.what(), Catch::Contains("instance 0: customer 4 cannot be served"));
      CHECK_THAT(e.what(), Catch::Contains("VRPTW"));
    }
  }
  const Problem problem = Problem::from_set(g.set, 0);
  CHECK_THROWS_AS(search(problem, SearchOptions{}), ConfigError);
  Solution bad;
  bad.routes = {{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}};  // far beyond one vehicle's capacity
  SearchOptions options;
  options.iterations = 10;
  CHECK_THROWS_WITH(search(problem, options, &bad), Catch::Contains("initial solution is infeasible"));
}
