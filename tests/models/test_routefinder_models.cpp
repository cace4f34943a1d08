// RouteFinder-protocol models: RF-TE, CaDA and RouteFinder's MTPOMO/MVMoE baselines. Parameter
// counts of the official classes, blocks on hand-checked inputs, random-weight rollouts on all 24
// variants for every strategy, CaDA's official attention mode, reward normalisation, and a tiny
// mixed-batch training run that must improve a fixed validation set.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>
#include <torch/optim/adam.h>

#include "core/error.h"
#include "envs/checker.h"
#include "envs/generator.h"
#include "models/cada_model.h"
#include "models/features.h"
#include "models/checkpoint.h"
#include "models/policy.h"
#include "support/models.h"
#include "train/reward_normalizer.h"

using namespace nco;
using namespace nco::model;
using namespace nco::test;

namespace {

ModelConfig rf(const std::string& backbone, const std::string& strategy = "pre", bool small_dims = false) {
  ModelConfig c = small_dims ? small(backbone, strategy) : full_size(backbone, strategy);
  c.protocol = Protocol::RouteFinder;
  c.task.reset();
  return c;
}

int64_t count(const std::string& backbone, const std::string& strategy = "pre") {
  return parameter_count(*build_model(rf(backbone, strategy)));
}

Instance rf_batch(const std::vector<Variant>& variants, int64_t n, uint64_t seed) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  return generate({Protocol::RouteFinder, n, 0}, variants, gen);
}

}  // namespace

TEST_CASE("RouteFinder-protocol parameter counts equal the official classes'") {
  CHECK(count("routefinder") == 1677824);
  CHECK(count("cada") == 3421488);
  CHECK(count("mtpomo") == 1289600);  // RouteFinder's own MTPOMO (docs/PROTOCOLS.md §4.2)
  CHECK(count("mvmoe_light") - count("mvmoe") == 16640);
  CHECK(count("routefinder", "carm") - count("routefinder") == 17536);
  CHECK(count("routefinder", "carm") == 1695360);
  CHECK(count("cada", "carm") - count("cada") == 18048);
  CHECK(count("cada", "carm") == 3439536);
  CHECK(count("routefinder", "fge") == count("routefinder"));
}

TEST_CASE("backbones refuse the protocol they are not defined for") {
  ModelConfig c = full_size("reld");
  c.protocol = Protocol::RouteFinder;
  CHECK_THROWS_WITH(build_model(c), Catch::Contains("defined on the mvmoe protocol only"));
  CHECK_THROWS_WITH(build_model(full_size("cada")), Catch::Contains("defined on the routefinder protocol only"));
  CHECK_THROWS_WITH(build_model(full_size("routefinder")), Catch::Contains("routefinder protocol only"));
}

TEST_CASE("RF-TE state-dict names are RouteFinder's") {
  const auto names = [] {
    std::vector<std::string> out;
    for (const auto& [name, t] : state_dict(*build_model(rf("routefinder")))) out.push_back(name);
    return out;
  }();
  for (const char* expected :
       {"encoder.init_embedding.project_global_feats.weight", "encoder.init_embedding.project_customers_feats.weight",
        "encoder.layers.0.norm_attn.normalizer.weight", "encoder.layers.5.attention.Wqkv.bias",
        "encoder.layers.3.ffn.l3.weight", "encoder.post_layers_norm.normalizer.weight",
        "decoder.context_embedding.project_context.weight", "decoder.pointer.project_out.weight",
        "decoder.project_node_embeddings.weight", "decoder.project_fixed_context.weight"}) {
    CHECK(std::find(names.begin(), names.end(), expected) != names.end());
  }
}

TEST_CASE("RF-TE and CaDA export only at the SwiGLU width their official classes derive from d") {
  CHECK(official_swiglu_width(64) == 256);    // floor(170.7) = 170, up to 256
  CHECK(official_swiglu_width(128) == 512);   // 341 -> 512
  CHECK(official_swiglu_width(96) == 256);
  CHECK(official_swiglu_width(256) == 768);   // 682 -> 768
  for (const std::string backbone : {"routefinder", "cada"}) {
    for (const int64_t d : {64, 128}) {
      INFO(backbone << " d=" << d);
      ModelConfig c = rf(backbone);
      c.embedding = d;
      c.heads = d / 16;
      c.ff_hidden = official_swiglu_width(d);
      CHECK(official_shape_mismatch(c).empty());
      // The exported shapes are the official ones: l1, l2 (W, d) and l3 (d, W) in every layer.
      const auto sd = state_dict(*build_model(c));
      int64_t checked = 0;
      for (const auto& [name, t] : sd) {
        // RF-TE's block is `ffn`, CaDA's `feed_forward`.
        const bool ffn = name.find(".ffn.") != std::string::npos || name.find(".feed_forward.") != std::string::npos;
        if (ffn && (name.find(".l1.weight") != std::string::npos || name.find(".l2.weight") != std::string::npos)) {
          CHECK(t.sizes().vec() == std::vector<int64_t>{official_swiglu_width(d), d});
          ++checked;
        } else if (ffn && name.find(".l3.weight") != std::string::npos) {
          CHECK(t.sizes().vec() == std::vector<int64_t>{d, official_swiglu_width(d)});
          ++checked;
        }
      }
      CHECK(checked > 0);
      c.ff_hidden = d * 2;
      CHECK_THAT(official_shape_mismatch(c), Catch::Contains("model.ff_hidden is " + std::to_string(d * 2)) &&
                                             Catch::Contains("train with model.ff_hidden=" + std::to_string(official_swiglu_width(d))));
    }
  }
  // Backbones without a SwiGLU block export whatever their width.
  ModelConfig mt = rf("mtpomo");
  mt.ff_hidden = 100;
  CHECK(official_shape_mismatch(mt).empty());
}

TEST_CASE("SwiGLU: l3(silu(l1 x) * l2 x) without biases") {
  torch::NoGradGuard no_grad;
  SwiGlu f(1, 1);
  for (auto& p : f->named_parameters()) p.value().fill_(p.key() == "l1.weight" ? 1.0f : p.key() == "l2.weight" ? 2.0f : 3.0f);
  const double x = 0.5, silu = x / (1 + std::exp(-x));
  CHECK(f(torch::full({1, 1}, x))[0][0].item<double>() == Approx(3 * silu * 2 * x));
  CHECK(f->parameters().size() == 3);
}

TEST_CASE("sparse top-k attention: k = all is dense attention, k = 1 takes the best-scoring value") {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(2);
  const auto q = torch::randn({2, 4, 5, 8}, gen), k = torch::randn({2, 4, 7, 8}, gen), v = torch::randn({2, 4, 7, 8}, gen);
  CHECK(torch::allclose(sparse_topk_attention(q, k, v, 7), multi_head_attention(q, k, v), 1e-6, 1e-6));
  const auto one = sparse_topk_attention(q, k, v, 1);
  const auto best = torch::matmul(q, k.transpose(2, 3)).argmax(3);  // (2, 4, 5)
  const auto picked = v.gather(2, best.unsqueeze(3).expand({2, 4, 5, 8})).transpose(1, 2).reshape({2, 5, 32});
  CHECK(torch::allclose(one, picked));
}

TEST_CASE("CaDA's prompt flags are [1 - O, O, TW, L, B]") {
  const Instance inst = rf_batch({Variant::parse("OVRPBLTW"), Variant::parse("CVRP"), Variant::parse("VRPMBL")}, 10, 1);
  const auto flags = cada_prompt_flags(inst);
  CHECK(flags[0].equal(torch::tensor({0.0f, 1.0f, 1.0f, 1.0f, 1.0f})));
  CHECK(flags[1].equal(torch::tensor({1.0f, 0.0f, 0.0f, 0.0f, 0.0f})));
  CHECK(flags[2].equal(torch::tensor({1.0f, 0.0f, 0.0f, 1.0f, 1.0f})));  // MB counts as B (CaDA has no MB flag)
  auto model = std::dynamic_pointer_cast<CadaModelImpl>(build_model(rf("cada", "pre", true)));
  const auto tokens = model->prompt(inst);
  CHECK(tokens.sizes() == at::IntArrayRef{3, 1, 32});
  CHECK_FALSE(torch::allclose(tokens[0], tokens[1]));
}

TEST_CASE("RouteFinder features: infinities become 0, orders as the official code has them") {
  const Instance inst = rf_batch({Variant::parse("CVRP"), Variant::parse("OVRPLTW")}, 5, 3);
  const auto [depot, customers] = routefinder_features(inst);
  CHECK(depot[0][0].equal(torch::tensor({0.0f, inst.locs[0][0][0].item<float>(), inst.locs[0][0][1].item<float>(), 0.0f, 0.0f})));
  CHECK(depot[1][0][0].item<float>() == 1.0f);                                  // open
  CHECK(depot[1][0][3].item<float>() == inst.route_limit[1].item<float>());     // finite limit
  CHECK(depot[1][0][4].item<float>() == Approx(4.6f));                          // depot window end
  CHECK(customers[0][2][5].item<float>() == 0.0f);                              // no TW: tw_end inf -> 0
  CHECK(customers[1][2][4].item<float>() == inst.tw_start[1][3].item<float>());  // [x, y, q, p, e, l, s]
  const auto [cada_depot, cada_customers] = baseline_features(inst, true);
  CHECK(cada_depot.size(2) == 3);
  CHECK(cada_customers[1][0][5].item<float>() == inst.locs[1][1][0].item<float>());  // [q, p, e, l, s, x, y]
}

TEST_CASE("random-weight rollouts on all 24 variants: feasible tours, no NaN, for every strategy") {
  torch::NoGradGuard no_grad;
  for (const char* backbone : {"routefinder", "cada", "mvmoe_light"}) {
    for (const char* strategy : {"pre", "fge", "carm"}) {
      DYNAMIC_SECTION(backbone << " " << strategy) {
        torch::manual_seed(1);
        auto model = build_model(rf(backbone, strategy, true));
        model->eval();
        const auto& variants = protocol_variants(Protocol::RouteFinder);
        const Instance inst = rf_batch(variants, 12, 4);  // one instance of each of the 24 variants
        RolloutOptions o;
        o.gen = at::make_generator<at::CPUGeneratorImpl>(5);
        const Rollout r = rollout(*model, inst, o);
        REQUIRE(torch::isfinite(r.chosen_prob).all().item<bool>());
        REQUIRE((r.chosen_prob > 0).all().item<bool>());
        SolutionSet sols;
        for (int64_t i = 0; i < inst.batch(); ++i) {
          const auto row = r.actions[i][3].contiguous();
          sols.tours.push_back(canonical_tour(std::vector<int64_t>(row.data_ptr<int64_t>(), row.data_ptr<int64_t>() + row.numel())));
          sols.costs.push_back(r.cost[i][3].item<double>());
        }
        for (const auto& rec : check_solutions(inst, sols)) {
          CHECK(rec.feasible);
          CHECK(rec.cost == Approx(rec.reference).margin(1e-5));
        }
      }
    }
  }
}

TEST_CASE("CaDA's official feasible_bias attention is neither PRE nor FGE") {
  torch::NoGradGuard no_grad;
  const Instance inst = rf_batch({Variant::parse("VRPTW"), Variant::parse("OVRPB")}, 12, 6);
  std::vector<at::Tensor> probs;
  for (const char* mask : {"feasible", "unvisited", "feasible_bias"}) {
    ModelConfig c = rf("cada", "pre", true);
    c.strategy.mask = parse_attention_mask(mask);
    torch::manual_seed(3);
    auto model = build_model(c);
    model->eval();
    Env env(inst);
    env.step(env.start_nodes());
    model->begin(inst, c10::nullopt);
    probs.push_back(model->next_probs(env));
    CHECK(torch::isfinite(probs.back()).all().item<bool>());
    CHECK(torch::equal(probs.back() > 0, env.feasible()));  // the pointer masks infeasible nodes in every mode
  }
  CHECK_FALSE(torch::allclose(probs[2], probs[0]));
  CHECK_FALSE(torch::allclose(probs[2], probs[1]));
}

TEST_CASE("reward normalisation: per-group running means, RouteFinder's pooled B groups") {
  const Instance inst = rf_batch({Variant::parse("VRPB"), Variant::parse("CVRP"), Variant::parse("VRPTW")}, 5, 7);
  train::RewardNormalizer rf_groups(0.25, train::RewardGrouping::RouteFinder);
  CHECK(rf_groups.groups(inst) == std::vector<int>{0, 0, 2});  // VRPB and CVRP share (O, TW, L) = (0, 0, 0)
  const auto reward = torch::tensor({-2.0f, -2.0f, -4.0f, -4.0f, -8.0f, -8.0f}).view({3, 2});
  const auto first = rf_groups.normalize(reward, inst);
  // Group 0 mean -3, group 2 mean -8: rewards divided by |mean|.
  CHECK(torch::allclose(first, torch::tensor({-2 / 3.0f, -2 / 3.0f, -4 / 3.0f, -4 / 3.0f, -1.0f, -1.0f}).view({3, 2})));
  const auto second = rf_groups.normalize(reward * 2, inst);  // group 0: 0.75 * -3 + 0.25 * -6 = -3.75
  CHECK(second[0][0].item<float>() == Approx(-4 / 3.75));
  train::RewardNormalizer by_variant(0.25, train::RewardGrouping::Variant);
  CHECK(by_variant.groups(inst) == std::vector<int>{8, 0, 2});
  CHECK_THROWS_AS(train::parse_reward_grouping("variants"), ConfigError);
}

TEST_CASE("a tiny mixed-batch REINFORCE run improves the greedy cost of a fixed validation set") {
  torch::manual_seed(11);
  auto model = build_model(rf("routefinder", "carm", true));
  auto gen = at::make_generator<at::CPUGeneratorImpl>(12);
  const auto& pool = protocol_variants(Protocol::RouteFinder);
  const std::vector<Variant> seen(pool.begin(), pool.begin() + 16);
  const Instance validation = rf_batch(sample_variants(seen, 32, gen), 20, 13);
  auto validate = [&] {
    torch::NoGradGuard no_grad;
    model->eval();
    const double cost = std::get<0>(rollout(*model, validation).cost.min(1)).mean().item<double>();
    model->train();
    return cost;
  };
  const double before = validate();
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(1e-3));
  train::RewardNormalizer normalizer;
  for (int step = 0; step < 40; ++step) {
    const Instance batch = generate({Protocol::RouteFinder, 20, 0}, sample_variants(seen, 32, gen), gen);
    RolloutOptions o;
    o.decode = Decode::Sample;
    o.gen = gen;
    const Rollout r = rollout(*model, batch, o);
    const auto reward = normalizer.normalize(-r.cost, batch);
    const auto advantage = reward - reward.mean(1, true);  // the POMO shared baseline
    const auto loss = -(advantage * r.log_prob).mean() + r.aux_loss;
    adam.zero_grad();
    loss.backward();
    adam.step();
  }
  const double after = validate();
  INFO("validation cost " << before << " -> " << after);
  CHECK(after < 0.9 * before);
}

TEST_CASE("the details the sources leave open are options: CARM's residual placement and init") {
  torch::NoGradGuard no_grad;
  ModelConfig zero = rf("routefinder", "carm", true);
  zero.carm_zero_init = true;
  for (const auto& p : build_model(zero)->named_parameters()) {
    if (p.key().find("carm_Wgamma") != std::string::npos) CHECK(p.value().abs().sum().item<double>() == 0);
  }
  const Instance inst = rf_batch({Variant::parse("VRPLTW"), Variant::parse("OVRPB")}, 10, 8);
  ModelConfig early = rf("routefinder", "carm", true);
  early.residual_before_projection = true;
  torch::manual_seed(4);
  auto a = build_model(rf("routefinder", "carm", true));
  torch::manual_seed(4);
  auto b = build_model(early);
  CHECK(parameter_count(*a) == parameter_count(*b));
  a->eval();
  b->eval();
  CHECK_FALSE(torch::allclose(rollout(*a, inst).chosen_prob, rollout(*b, inst).chosen_prob));
}
