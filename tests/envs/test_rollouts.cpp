// Random feasible policies on every variant of both protocols: episodes end, no row is ever
// fully masked, nothing is NaN, and the tours pass the checker with the same cost.
#include <catch2/catch.hpp>

#include <torch/torch.h>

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
