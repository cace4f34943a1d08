// Simulation-guided beam search: its degenerate width is greedy decoding, it never returns a
// tour worse than greedy or one the env refuses, and it is a function of its inputs.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>

#include "core/error.h"
#include "envs/checker.h"
#include "envs/generator.h"
#include "models/policy.h"
#include "search/sgbs.h"
#include "search/search_support.h"
#include "support/models.h"

using namespace nco;
using namespace nco::model;
using nco::test::check_tours_replay;
using nco::test::small;

TEST_CASE("SGBS with beam 1 and expansion 1 is greedy decoding from the best POMO start") {
  for (const char* backbone : {"mtpomo", "reld"}) {
    DYNAMIC_SECTION(backbone) {
      auto model = test::seeded_model(small(backbone, "carm"));
      const Instance inst = test::generated(Protocol::Mvmoe, "VRPBLTW");
      RolloutOptions o;
      const Rollout greedy = rollout(*model, inst, o);
      const auto [cost, start] = greedy.cost.min(1);
      const auto out = search::sgbs(*model, inst, {1, 1}, o);
      CHECK(torch::equal(out.cost, cost));
      CHECK(torch::equal(out.greedy_cost, cost));
      // The final beam holds the same tours; their costs are summed over fewer steps (the POMO
      // rollout runs until its last start is done), so they may differ in the last bit.
      CHECK(torch::allclose(out.final_cost, cost, 1e-6, 0));
      const int64_t t = greedy.actions.size(2);
      const auto tours = greedy.actions.gather(1, start.view({-1, 1, 1}).expand({-1, 1, t})).squeeze(1);
      CHECK(torch::equal(out.actions.slice(1, 0, t), tours));
      CHECK((out.actions.slice(1, t) == 0).all().item<bool>());
    }
  }
}

TEST_CASE("SGBS never returns a tour worse than greedy, and every tour it returns replays feasible") {
  struct Case {
    const char* backbone;
    Protocol protocol;
    const char* variant;
  };
  for (const Case& c : {Case{"mtpomo", Protocol::Mvmoe, "OVRPBLTW"}, Case{"mvmoe", Protocol::Mvmoe, "VRPTW"},
                        Case{"reld", Protocol::Mvmoe, "CVRP"}, Case{"routefinder", Protocol::RouteFinder, "VRPMBTW"},
                        Case{"cada", Protocol::RouteFinder, "OVRPL"}}) {
    for (const char* strategy : {"pre", "carm"}) {
      DYNAMIC_SECTION(c.backbone << " " << strategy << " " << c.variant) {
        ModelConfig config = small(c.backbone, strategy);
        config.protocol = c.protocol;
        auto model = test::seeded_model(config);
        const Instance inst = test::generated(c.protocol, c.variant);
        const auto out = search::sgbs(*model, inst, {4, 4}, {});
        CHECK((out.cost <= out.greedy_cost).all().item<bool>());
        CHECK((out.cost <= out.final_cost).all().item<bool>());
        check_tours_replay(inst, out);
        // Deterministic: the same search again gives the same tours.
        const auto again = search::sgbs(*model, inst, {4, 4}, {});
        CHECK(torch::equal(again.actions, out.actions));
        CHECK(again.decoder_calls == out.decoder_calls);
      }
    }
  }
}

TEST_CASE("a wider SGBS finds tours at least as good on average on a trained-looking model") {
  // With random weights the model's preferences are arbitrary, so only the guarantee against the
  // search's own start holds per row; averaged over rows a wider beam should not lose to greedy.
  auto model = test::seeded_model(small("mtpomo", "pre"));
  const Instance inst = test::generated(Protocol::Mvmoe, "CVRP", 8, 20);
  const auto out = search::sgbs(*model, inst, {4, 4}, {});
  CHECK(out.cost.mean().item<double>() < out.greedy_cost.mean().item<double>());
}

TEST_CASE("SGBS refuses widths below 1 and batch-coupled models") {
  auto model = test::seeded_model(small("mtpomo"));
  const Instance inst = test::generated(Protocol::Mvmoe, "CVRP", 1);
  CHECK_THROWS_AS(search::sgbs(*model, inst, {0, 4}, {}), ConfigError);
  CHECK_THROWS_WITH(search::sgbs(*model, inst, {4, 0}, {}), Catch::Contains("expansion must be at least 1"));
  auto light = test::seeded_model(small("mvmoe_light"));
  CHECK_THROWS_WITH(search::sgbs(*light, inst, {4, 4}, {}), Catch::Contains("decodes a batch as a whole"));
}
