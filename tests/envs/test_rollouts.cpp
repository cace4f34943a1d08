// Random feasible policies on every variant of both protocols: episodes end, no row is ever
// fully masked, nothing is NaN, and the tours pass the checker with the same cost.
#include <catch2/catch.hpp>

#include <torch/types.h>

#include "envs/checker.h"
#include "envs/env.h"
#include "envs/generator.h"

using namespace nco;

namespace {

struct Rollout {
  torch::Tensor actions;  // [B, P, T]
  torch::Tensor cost;     // [B, P]
};

Rollout random_rollout(const Instance& inst, at::Generator& gen) {
  Env env(inst);
  const int64_t b = env.batch(), p = env.pomo(), n1 = env.nodes();
  env.step(env.start_nodes());
  const ContextLayout layout = inst.protocol == Protocol::Mvmoe ? ContextLayout::Mvmoe : ContextLayout::RouteFinder;
  int64_t guard = 0;
  while (!env.done()) {
    REQUIRE(env.feasible().any(2).all().item<bool>());     // never an all-masked row
    REQUIRE(env.unvisited().any(2).all().item<bool>());    // FGE attention never empty either
    REQUIRE(torch::isfinite(env.context(layout)).all().item<bool>());
    if (inst.protocol == Protocol::RouteFinder) REQUIRE(torch::isfinite(env.context(ContextLayout::Cada)).all().item<bool>());
    const auto weights = env.feasible().to(torch::kFloat32).view({b * p, n1});
    env.step(torch::multinomial(weights, 1, false, gen).view({b, p}));
    REQUIRE(++guard <= 2 * n1 + 2);  // every customer once, a depot visit at most after each
  }
  return {env.actions(), env.cost()};
}

}  // namespace

TEST_CASE("random rollouts of every variant terminate cleanly and check feasible") {
  for (Protocol protocol : {Protocol::Mvmoe, Protocol::RouteFinder}) {
    for (const Variant& v : protocol_variants(protocol)) {
      DYNAMIC_SECTION(protocol_name(protocol) << " " << v.name()) {
        auto gen = at::make_generator<at::CPUGeneratorImpl>(11);
        const Instance inst = generate({protocol, 20, 0}, v, 3, gen);
        const Rollout r = random_rollout(inst, gen);
        REQUIRE(torch::isfinite(r.cost).all().item<bool>());
        // Replay trajectory p of every instance through the checker.
        for (int64_t p = 0; p < r.actions.size(1); p += 7) {
          SolutionSet sols;
          sols.source = "rollout";
          const auto acts = r.actions.select(1, p).contiguous();
          for (int64_t i = 0; i < inst.batch(); ++i) {
            std::vector<int64_t> raw(acts[i].data_ptr<int64_t>(), acts[i].data_ptr<int64_t>() + acts.size(1));
            sols.tours.push_back(canonical_tour(raw));
            sols.costs.push_back(r.cost[i][p].item<double>());
          }
          for (const auto& rec : check_solutions(inst, sols)) {
            CHECK(rec.feasible);
            CHECK(rec.cost == Approx(rec.reference).margin(1e-5));
          }
        }
      }
    }
  }
}

TEST_CASE("mixed-variant batches roll out cleanly too") {
  for (Protocol protocol : {Protocol::Mvmoe, Protocol::RouteFinder}) {
    auto gen = at::make_generator<at::CPUGeneratorImpl>(12);
    const auto variants = sample_variants(protocol_variants(protocol), 12, gen);
    const Rollout r = random_rollout(generate({protocol, 20, 0}, variants, gen), gen);
    CHECK(torch::isfinite(r.cost).all().item<bool>());
  }
}

TEST_CASE("gathered trajectories continue exactly as the ones they copy") {
  for (Protocol protocol : {Protocol::Mvmoe, Protocol::RouteFinder}) {
    for (const Variant& v : protocol_variants(protocol)) {
      DYNAMIC_SECTION(protocol_name(protocol) << " " << v.name()) {
        auto gen = at::make_generator<at::CPUGeneratorImpl>(5);
        const Instance inst = generate({protocol, 20, 0}, v, 3, gen);
        Env env(inst);
        const int64_t b = env.batch(), p = env.pomo(), n1 = env.nodes();
        env.step(env.start_nodes());
        auto random_feasible = [&](const Env& e) {
          const auto weights = e.feasible().to(torch::kFloat32).view({b * e.pomo(), n1});
          return torch::multinomial(weights, 1, false, gen).view({b, e.pomo()});
        };
        for (int k = 0; k < 4; ++k) env.step(random_feasible(env));
        // More rows than there are, with repeats: a beam that branches.
        const auto index = torch::randint(0, p, {b, p + 3}, gen, torch::kLong);
        Env copy = env.gather_trajectories(index);
        REQUIRE(copy.pomo() == p + 3);
        REQUIRE(copy.steps() == env.steps());
        auto rows = [&](const torch::Tensor& t) {
          if (t.dim() == 2) return t.gather(1, index);
          return t.gather(1, index.unsqueeze(2).expand({b, index.size(1), t.size(2)}));
        };
        const ContextLayout layout = protocol == Protocol::Mvmoe ? ContextLayout::Mvmoe : ContextLayout::RouteFinder;
        int64_t guard = 0;
        while (true) {
          CHECK(torch::equal(copy.feasible(), rows(env.feasible())));
          CHECK(torch::equal(copy.unvisited(), rows(env.unvisited())));
          CHECK(torch::equal(copy.finished(), rows(env.finished())));
          CHECK(torch::equal(copy.current_node(), rows(env.current_node())));
          CHECK(torch::equal(copy.context(layout), rows(env.context(layout))));
          CHECK(torch::equal(copy.actions(), rows(env.actions())));
          CHECK(torch::equal(copy.cost(), rows(env.cost())));
          const auto a = env.state_variables(), c = copy.state_variables();
          REQUIRE(a.size() == c.size());
          for (std::size_t i = 0; i < a.size(); ++i) CHECK(torch::equal(c[i].second, rows(a[i].second)));
          if (env.done()) break;
          const auto action = random_feasible(env);
          env.step(action);
          copy.step(action.gather(1, index));
          REQUIRE(++guard <= 2 * n1 + 2);
        }
        CHECK(copy.done());
      }
    }
  }
  auto gen = at::make_generator<at::CPUGeneratorImpl>(1);
  Env env(generate({Protocol::Mvmoe, 20, 0}, Variant::parse("CVRP"), 2, gen));
  CHECK_THROWS_WITH(env.gather_trajectories(torch::zeros({3, 2}, torch::kLong)), Catch::Contains("[2, P'] int64 index"));
  CHECK_THROWS_WITH(env.gather_trajectories(torch::full({2, 2}, env.pomo(), torch::kLong)),
                    Catch::Contains("outside the 20 trajectories"));
}
