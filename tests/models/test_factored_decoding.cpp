// Factored decoding (DecoderImpl::set_factored) is the same math as the official operations in
// another float order: the node-biased pointer it scores with has the plain expression's forward
// and gradients (finite differences in float64), and on every backbone and context module a
// factored rollout gives the official operations' probabilities and gradients within 1e-5, the
// combine being folded into the pointer keys exactly where the state is the combine's output.
// (The golden tests run the official weights both ways: tests/models/test_golden_models.cpp.)
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>
#include <torch/autograd.h>

#include <cmath>

#include "envs/generator.h"
#include "models/decoder.h"
#include "models/glimpse.h"
#include "models/model.h"
#include "models/policy.h"
#include "support/gradients.h"
#include "support/models.h"

using namespace nco;
using namespace nco::test;

TEST_CASE("the pointer with a node bias has the plain expression's forward and gradients") {
  auto inputs = [](torch::Dtype dtype, int64_t b, int64_t p, int64_t m, int64_t d) {
    const auto in = pointer_inputs(23, dtype, b, p, m, d);
    auto bias = torch::randn({b, 1, m}, in.state.options()).requires_grad_(true);
    return std::make_tuple(in.state, in.keys, bias, in.allowed);
  };
  auto plain = [](const at::Tensor& s, const at::Tensor& k, const at::Tensor& bias, const at::Tensor& allowed) {
    const auto mask = torch::zeros(allowed.sizes(), s.options()).masked_fill_(~allowed, -INFINITY);
    return torch::softmax(10.0 * torch::tanh((torch::matmul(s, k) + bias) / std::sqrt(static_cast<double>(s.size(2)))) + mask, 2);
  };
  SECTION("forward bitwise, gradients within 1e-5 relative (float32, decoder shapes)") {
    const auto [state, keys, bias, allowed] = inputs(torch::kFloat32, 4, 20, 21, 128);
    const auto expected = plain(state, keys, bias, allowed);
    const auto got = model::pointer_probs(state, keys, allowed, 10.0, bias);
    CHECK(torch::equal(expected, got));
    const auto w = torch::randn(expected.sizes());
    const auto ge = torch::autograd::grad({(expected * w).sum()}, {state, keys, bias});
    const auto gg = torch::autograd::grad({(got * w).sum()}, {state, keys, bias});
    for (std::size_t i = 0; i < 3; ++i) {
      INFO("input " << i);
      CHECK(max_relative(gg[i], ge[i]) < 1e-5);
    }
  }
  SECTION("without autograd, the plain expression's bits") {
    const auto [state, keys, bias, allowed] = inputs(torch::kFloat32, 2, 7, 8, 128);
    const torch::NoGradGuard no_grad;
    CHECK(torch::equal(model::pointer_probs(state, keys, allowed, 10.0, bias), plain(state, keys, bias, allowed)));
  }
  SECTION("gradients match central finite differences (float64)") {
    const auto [state, keys, bias, allowed] = inputs(torch::kFloat64, 1, 3, 4, 2);
    const auto w = torch::randn({1, 3, 4}, torch::kFloat64);
    auto loss = [&] { return (model::pointer_probs(state, keys, allowed, 10.0, bias) * w).sum(); };
    const auto analytic = torch::autograd::grad({loss()}, {state, keys, bias});
    check_finite_differences(loss, {state, keys, bias}, analytic);
  }
}

namespace {

struct FactoredCase {
  const char* backbone;
  const char* strategy;
  Protocol protocol;
  bool folds;  ///< the combine folds into the pointer keys
};

// Every backbone, every context module (PRE and FGE share concat; the ablation presets bring
// pre_linear and post_linear), both parameter layouts, dense, MoE and MVMoE-L combines.
const FactoredCase kCases[] = {
    {"mtpomo", "pre", Protocol::Mvmoe, true},           {"mtpomo", "fge", Protocol::Mvmoe, true},
    {"mtpomo", "carm", Protocol::Mvmoe, false},         {"mtpomo", "fge_prelinear", Protocol::Mvmoe, false},
    {"mtpomo", "fge_postlinear", Protocol::Mvmoe, false}, {"pomo", "pre", Protocol::Mvmoe, true},
    {"mvmoe", "pre", Protocol::Mvmoe, true},           {"mvmoe_light", "pre", Protocol::Mvmoe, false},
    {"reld", "pre", Protocol::Mvmoe, false},            {"reld", "carm", Protocol::Mvmoe, false},
    {"routefinder", "pre", Protocol::RouteFinder, true}, {"routefinder", "carm", Protocol::RouteFinder, false},
    {"cada", "pre", Protocol::RouteFinder, true},
};

struct Replay {
  at::Tensor chosen_prob;
  std::vector<at::Tensor> grads;
  bool folded;
};

}  // namespace

TEST_CASE("factored decoding gives the official operations' probabilities and gradients within 1e-5") {
  for (const FactoredCase& c : kCases) {
    DYNAMIC_SECTION(c.backbone << " " << c.strategy) {
      model::ModelConfig config = small(c.backbone, c.strategy);
      config.protocol = c.protocol;
      if (c.protocol == Protocol::RouteFinder) config.task.reset();
      torch::manual_seed(3);
      auto m = model::build_model(config);
      m->train();
      auto gen = at::make_generator<at::CPUGeneratorImpl>(11);
      // Every constraint (single-task POMO reads its own task's).
      const Variant variant = config.task ? *config.task : Variant::parse("OVRPBLTW");
      const Instance inst = generate({c.protocol, 20, 0}, variant, 3, gen);
      const auto params = m->parameters();

      // The tours of a sampled rollout, replayed both ways: the same actions, whatever a near-tie does.
      model::RolloutOptions sampled;
      sampled.decode = model::Decode::Sample;
      sampled.gen = at::make_generator<at::CPUGeneratorImpl>(5);
      const auto actions = model::rollout(*m, inst, sampled).actions;
      auto replay = [&](bool factored) {
        model::RolloutOptions o;
        o.forced_actions = actions;
        o.factored = factored;
        o.gen = at::make_generator<at::CPUGeneratorImpl>(9);  // MoE gating noise, MVMoE-L's branches: the same draws
        const auto r = model::rollout(*m, inst, o);
        const bool folded = m->light_decoder().folds_combine();
        return Replay{r.chosen_prob, torch::autograd::grad({r.log_prob.sum()}, params, {}, c10::nullopt, false, true), folded};
      };
      const Replay official = replay(false);
      const Replay factored = replay(true);
      CHECK_FALSE(official.folded);
      CHECK(factored.folded == c.folds);
      const double prob_diff = (factored.chosen_prob - official.chosen_prob).abs().max().item<double>();
      INFO("largest probability difference " << prob_diff);
      CHECK(prob_diff < 1e-5);
      // Norm-wise per tensor, ||g' - g|| <= 1e-5 ||g||, with a floor of 1e-7 of the whole
      // gradient's norm for the tensors whose gradient is zero in exact arithmetic and round-off
      // here (e.g. a bias just before an instance norm, which removes it).
      double whole = 0.0;
      for (const auto& g : official.grads) {
        if (g.defined()) whole += g.square().sum().item<double>();
      }
      whole = std::sqrt(whole);
      const auto names = m->named_parameters().keys();
      for (std::size_t i = 0; i < params.size(); ++i) {
        REQUIRE(factored.grads[i].defined() == official.grads[i].defined());
        if (!official.grads[i].defined()) continue;
        const double norm = official.grads[i].norm().item<double>();
        const double diff = (factored.grads[i] - official.grads[i]).norm().item<double>();
        INFO(names[i] << ": |g| " << norm << ", |g' - g| " << diff << ", whole gradient " << whole);
        CHECK(diff <= 1e-5 * norm + 1e-7 * whole);
      }
    }
  }
}

TEST_CASE("factored decoding switches off to the official bits, and refolds for each batch") {
  torch::manual_seed(4);
  auto m = model::build_model(small("mtpomo", "pre"));
  m->eval();
  const torch::NoGradGuard no_grad;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(12);
  const Instance a = generate({Protocol::Mvmoe, 20, 0}, Variant::parse("CVRP"), 2, gen);
  const Instance b = generate({Protocol::Mvmoe, 20, 0}, Variant::parse("CVRP"), 2, gen);
  model::RolloutOptions exact, factored;
  factored.factored = true;
  const auto before = model::rollout(*m, a, exact);
  (void)model::rollout(*m, b, factored);
  CHECK(m->light_decoder().folds_combine());
  // Another batch folds its own keys: the factored rollout of a is a's, not b's.
  const auto on_a = model::rollout(*m, a, factored);
  CHECK((on_a.chosen_prob - before.chosen_prob).abs().max().item<double>() < 1e-5);
  const auto after = model::rollout(*m, a, exact);
  CHECK_FALSE(m->light_decoder().folds_combine());
  CHECK(torch::equal(after.chosen_prob, before.chosen_prob));
  CHECK(torch::equal(after.actions, before.actions));
}
