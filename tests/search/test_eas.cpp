// Efficient active search and SGBS+EAS: with no iteration they are greedy decoding bit for bit;
// they never return a tour worse than greedy or one the env refuses; they learn (the sampled
// tours improve as the per-row parameters train); they leave the model as they found it; and a
// row's result does not depend on which rows share its batch.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>

#include "core/error.h"
#include "envs/checker.h"
#include "envs/generator.h"
#include "models/policy.h"
#include "search/eas.h"
#include "search/row_draws.h"
#include "search/sgbs_eas.h"
#include "runtime/thread_layout.h"
#include "search/search_support.h"
#include "support/models.h"

using namespace nco;
using namespace nco::model;
using nco::test::check_tours_replay;
using nco::test::small;

namespace {

search::EasOptions options(search::EasParameters parameters, int64_t iterations) {
  search::EasOptions o;
  o.parameters = parameters;
  o.iterations = iterations;
  return o;
}


// Every parameter's values and trainability, to compare before and after a search.
struct Snapshot {
  std::vector<at::Tensor> values;
  std::vector<bool> trainable;

  explicit Snapshot(const torch::nn::Module& m) {
    for (const auto& p : m.parameters()) {
      values.push_back(p.detach().clone());
      trainable.push_back(p.requires_grad());
    }
  }
  bool same_as(const torch::nn::Module& m) const {
    const auto now = m.parameters();
    if (now.size() != values.size()) return false;
    for (std::size_t i = 0; i < now.size(); ++i) {
      if (!torch::equal(now[i], values[i]) || now[i].requires_grad() != trainable[i]) return false;
    }
    return true;
  }
};

const search::EasParameters kBoth[] = {search::EasParameters::Embeddings, search::EasParameters::Layer};
const char* name_of(search::EasParameters p) { return p == search::EasParameters::Embeddings ? "eas-emb" : "eas-lay"; }

}  // namespace

TEST_CASE("EAS with 0 iterations is greedy decoding from every POMO start, bit for bit") {
  train::use_single_threaded_kernels();  // as nco-eval's workers run (EAS's small products lose to OpenMP's waits)
  auto model = test::seeded_model(small("mtpomo", "carm"));
  const Instance inst = test::generated(Protocol::Mvmoe, "VRPBLTW");
  const Rollout greedy = rollout(*model, inst, {});
  const auto [cost, start] = greedy.cost.min(1);
  for (const auto parameters : kBoth) {
    DYNAMIC_SECTION(name_of(parameters)) {
      const auto out = search::eas(*model, inst, options(parameters, 0), {});
      CHECK(out.iterations == 0);
      CHECK(torch::equal(out.cost, cost));
      CHECK(torch::equal(out.greedy_cost, cost));
      const int64_t t = greedy.actions.size(2);
      CHECK(torch::equal(out.actions.slice(1, 0, t), greedy.actions.gather(1, start.view({-1, 1, 1}).expand({-1, 1, t})).squeeze(1)));
    }
  }
  SECTION("sgbs-eas with 0 loops") {
    search::SgbsEasOptions o = search::published_sgbs_eas_options();
    o.eas.iterations = 0;
    CHECK(torch::equal(search::sgbs_eas(*model, inst, o, {}).cost, cost));
  }
}

TEST_CASE("EAS never returns a tour worse than greedy, every tour replays feasible, and the model is left unchanged") {
  struct Case {
    const char* backbone;
    Protocol protocol;
    const char* variant;
  };
  for (const Case& c : {Case{"mtpomo", Protocol::Mvmoe, "OVRPBLTW"}, Case{"mvmoe", Protocol::Mvmoe, "VRPTW"},
                        Case{"reld", Protocol::Mvmoe, "CVRP"}, Case{"routefinder", Protocol::RouteFinder, "VRPMBTW"},
                        Case{"cada", Protocol::RouteFinder, "OVRPL"}}) {
    for (const char* strategy : {"pre", "carm"}) {
      for (const auto parameters : kBoth) {
        DYNAMIC_SECTION(c.backbone << " " << strategy << " " << c.variant << " " << name_of(parameters)) {
          ModelConfig config = small(c.backbone, strategy);
          config.protocol = c.protocol;
          auto model = test::seeded_model(config);
          const Instance inst = test::generated(c.protocol, c.variant);
          const Snapshot before(*model);
          const auto out = search::eas(*model, inst, options(parameters, 4), {});
          CHECK(out.iterations == 4);
          CHECK((out.cost <= out.greedy_cost).all().item<bool>());
          check_tours_replay(inst, out);
          CHECK(before.same_as(*model));
          // The decoder is unadapted again: greedy decoding gives what it gave before.
          CHECK(torch::equal(std::get<0>(rollout(*model, inst, {}).cost.min(1)), out.greedy_cost));
        }
      }
    }
  }
}

TEST_CASE("SGBS+EAS never returns a tour worse than greedy or SGBS's start, and replays feasible") {
  auto model = test::seeded_model(small("mtpomo", "carm"));
  const Instance inst = test::generated(Protocol::Mvmoe, "CVRPTW");
  const Snapshot before(*model);
  search::SgbsEasOptions o = search::published_sgbs_eas_options();
  o.eas.iterations = 2;
  const auto out = search::sgbs_eas(*model, inst, o, {});
  CHECK(out.iterations == 2);
  CHECK((out.cost <= out.greedy_cost).all().item<bool>());
  CHECK((out.cost <= out.final_cost).all().item<bool>());
  check_tours_replay(inst, out);
  CHECK(before.same_as(*model));
  o.eas.parameters = search::EasParameters::Embeddings;
  CHECK_THROWS_AS(search::sgbs_eas(*model, inst, o, {}), ConfigError);
}

TEST_CASE("EAS learns: the sampled tours of later iterations are shorter than the first ones") {
  // The REINFORCE step raises the probability of tours better than their row's mean; with the
  // sign wrong, or the parameters not reaching the policy, the sampled costs would not fall.
  for (const auto parameters : kBoth) {
    DYNAMIC_SECTION(name_of(parameters)) {
      auto model = test::seeded_model(small("mtpomo", "pre"));
      const Instance inst = test::generated(Protocol::Mvmoe, "CVRP", 4, 20);
      search::EasOptions o = options(parameters, 40);
      o.learning_rate = 0.02;  // a random model is far from any optimum: larger steps show the trend in 40
      search::EasRun run(*model, inst, o, {});
      run.iterate();
      const double first = -run.pomo_reward().mean().item<double>();
      while (!run.spent()) run.iterate();
      const double last = -run.pomo_reward().mean().item<double>();
      CHECK(last < 0.97 * first);
    }
  }
}

TEST_CASE("an EAS row's result does not depend on the rows beside it") {
  // What makes nco-eval's EAS results the same for any number of cores and any task cut: each
  // row's draws come from its own stream, and its parameters see its own loss alone.
  auto model = test::seeded_model(small("mtpomo", "carm"));
  const Instance inst = test::generated(Protocol::Mvmoe, "VRPL", 4, 20);
  std::vector<uint64_t> seeds;
  for (int64_t r = 0; r < 4; ++r) seeds.push_back(search::row_seed(7, r, 0));
  for (const auto parameters : kBoth) {
    DYNAMIC_SECTION(name_of(parameters)) {
      search::EasOptions o = options(parameters, 5);
      o.row_seeds = seeds;
      const auto whole = search::eas(*model, inst, o, {});
      o.row_seeds = {seeds.begin() + 1, seeds.begin() + 3};
      const auto part = search::eas(*model, inst.slice(1, 3), o, {});
      CHECK(torch::equal(part.cost, whole.cost.slice(0, 1, 3)));
      CHECK(torch::equal(part.actions, whole.actions.slice(0, 1, 3)));
      o.row_seeds = seeds;
      CHECK(torch::equal(search::eas(*model, inst, o, {}).actions, whole.actions));  // and again, the same
    }
  }
}

TEST_CASE("EAS stops at its time budget and refuses bad settings") {
  auto model = test::seeded_model(small("mtpomo"));
  const Instance inst = test::generated(Protocol::Mvmoe, "CVRP", 2);
  search::EasOptions o = options(search::EasParameters::Layer, 1000000);
  o.seconds = 1e-9;  // spent by the greedy start already
  const auto out = search::eas(*model, inst, o, {});
  CHECK(out.iterations == 0);
  CHECK(torch::equal(out.cost, out.greedy_cost));
  CHECK_THROWS_WITH(search::eas(*model, inst, options(search::EasParameters::Layer, -1), {}),
                    Catch::Contains("iterations must be 0 or more"));
  o = options(search::EasParameters::Layer, 1);
  o.learning_rate = 0;
  CHECK_THROWS_AS(search::eas(*model, inst, o, {}), ConfigError);
  auto light = test::seeded_model(small("mvmoe_light"));
  CHECK_THROWS_WITH(search::eas(*light, inst, options(search::EasParameters::Layer, 1), {}),
                    Catch::Contains("decodes a batch as a whole"));
  c10::InferenceMode inference;
  CHECK_THROWS_WITH(search::eas(*model, inst, options(search::EasParameters::Layer, 1), {}), Catch::Contains("InferenceMode"));
}

TEST_CASE("draws by inversion never pick a node of probability 0 and follow the distribution") {
  const auto probs = torch::tensor({0.0f, 0.25f, 0.0f, 0.75f}).view({1, 1, 4}).expand({1, 4000, 4}).contiguous();
  auto gen = at::make_generator<at::CPUGeneratorImpl>(3);
  const auto u = torch::rand({1, 4000}, gen);
  const auto node = search::draw_by_inversion(probs, u);
  CHECK(((node == 1) | (node == 3)).all().item<bool>());
  // 4000 draws of p = 0.75: the count's standard deviation is sqrt(4000 * 0.75 * 0.25) = 27.4; 5 of them.
  CHECK(std::abs((node == 3).sum().item<int64_t>() - 3000) < 137);
  CHECK((search::draw_by_inversion(probs, torch::ones({1, 4000})) == 3).all().item<bool>());  // u at 1: the last positive node
}
