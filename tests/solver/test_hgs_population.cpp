// HGS's population (src/solver/hgs_population.{h,cpp}): the two prices of excess adapt each to its
// own share of the local search's first outputs.
#include <catch2/catch.hpp>

#include <torch/types.h>

#include <tuple>
#include <utility>
#include <vector>

#include "solver/hgs_individual.h"
#include "solver/hgs_population.h"
#include "support/solver_sets.h"

using namespace nco;
using namespace nco::solver;
using namespace nco::test;

namespace {

// The two customers' routes, priced at penalty 1.
HgsIndividual evaluated(const HgsData& data, std::vector<std::vector<int>> routes) {
  HgsIndividual individual;
  individual.routes = std::move(routes);
  individual.evaluate(data, Penalty(1.0));
  return individual;
}

}  // namespace

TEST_CASE("HGS's prices: excess load aims at a fifth of outputs without it, time warp at 65 % punctual") {
  // Two customers of 0.6 each (together 0.2 over the capacity) whose windows make the shared route
  // 0.05 late; apart, each on time. So an output either carries both excesses or neither, and one
  // stream of outputs is "feasible" and "punctual" in the same share: any difference between the
  // two prices' moves comes from their targets.
  const Problem problem = two_windowed_customers(1.01f, 1.15f, 0.6f);
  const HgsParameters params;
  REQUIRE(params.target_feasible == 0.2);
  REQUIRE(params.target_punctual == 0.65);
  const HgsData data(problem, params);

  const HgsIndividual shared = evaluated(data, {{1, 2}}), apart = evaluated(data, {{1}, {2}});
  REQUIRE(shared.excess > 0.0);
  REQUIRE(shared.warp == Approx(0.05).margin(1e-6));
  REQUIRE(apart.feasible);

  // 100 first outputs, `clean` of them without either excess; then one adaptation.
  auto adapted = [&](int clean) {
    Random random(5);
    HgsPopulation population(data, random);
    for (int k = 0; k < 100; ++k) population.add(k < clean ? apart : shared, true);
    const Penalty before = population.penalty();
    population.adapt_penalty();
    const Penalty after = population.penalty();
    return std::make_pair(after.load / before.load, after.warp / before.warp);
  };
  // 30 %: above the load's band (0.15-0.25), below the warp's (0.60-0.70).
  auto [load, warp] = adapted(30);
  CHECK(load == Approx(0.85));
  CHECK(warp == Approx(1.2));
  // 65 %: the warp price holds, the load price still falls.
  std::tie(load, warp) = adapted(65);
  CHECK(load == Approx(0.85));
  CHECK(warp == Approx(1.0));
  // 20 %: the load price holds, the warp price rises.
  std::tie(load, warp) = adapted(20);
  CHECK(load == Approx(1.0));
  CHECK(warp == Approx(1.2));
  // 80 %: both fall.
  std::tie(load, warp) = adapted(80);
  CHECK(load == Approx(0.85));
  CHECK(warp == Approx(0.85));
}

TEST_CASE("HGS's restart empties the population, keeps the best found and counts the next best afresh") {
  // Loose windows and small demands: both one shared route and two single-customer routes are
  // feasible, the shared route the shorter (legs 1 + 0.2 + 1 against 4).
  const Problem problem = two_windowed_customers(10.0f, 10.0f, 0.3f);
  const HgsParameters params;
  const HgsData data(problem, params);
  const HgsIndividual shared = evaluated(data, {{1, 2}}), apart = evaluated(data, {{1}, {2}});
  REQUIRE(shared.feasible);
  REQUIRE(apart.feasible);
  REQUIRE(shared.distance < apart.distance);

  Random random(7);
  HgsPopulation population(data, random);
  CHECK(population.add(shared, true));
  CHECK_FALSE(population.add(apart, true));  // not better than what this population has
  population.restart();
  CHECK(population.size() == 0);
  REQUIRE(population.best());
  CHECK(population.best()->routes == shared.routes);
  // After the restart the worse solution is the new population's best (what resets the idle count
  // of the search), but not the answer's.
  CHECK(population.add(apart, true));
  CHECK(population.best()->routes == shared.routes);
}
