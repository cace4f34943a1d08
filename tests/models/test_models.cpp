// Model blocks, backbones and query strategies: parameter counts (the official classes' and the paper's),
// state-dict names, the strategies' defining properties, rollouts and checkpoints.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "envs/checker.h"
#include "envs/generator.h"
#include "models/attention_model.h"
#include "models/checkpoint.h"
#include "models/policy.h"
#include "support/skip.h"
#include "support/models.h"
#include "config/run_config.h"

using namespace nco;
using namespace nco::model;
using namespace nco::test;

namespace {

int64_t count(const std::string& backbone, const std::string& strategy = "pre", bool idt = true) {
  ModelConfig c = full_size(backbone, strategy);
  c.idt = idt;
  return parameter_count(*build_model(c));
}

}  // namespace

TEST_CASE("parameter counts at d=128, 6 layers, 8 heads, FFN 512 equal the official classes'") {
  CHECK(count("mtpomo") == 1254656);
  CHECK(count("mvmoe") == 3682176);
  CHECK(count("mvmoe_light") == 3698944);
  CHECK(count("reld") == 1383808);
  // Single-task POMO: CVRP / OVRP / VRPTW / OVRPLTW (docs/PROTOCOLS.md §4.1).
  for (auto [task, n] : {std::pair<const char*, int64_t>{"CVRP", 1254016}, {"OVRP", 1254144}, {"VRPTW", 1254400}, {"OVRPLTW", 1254656}}) {
    ModelConfig c = full_size("pomo");
    c.task = Variant::parse(task);
    CHECK(parameter_count(*build_model(c)) == n);
  }
}

TEST_CASE("the strategies add the paper's parameter deltas") {
  const int64_t base = count("mtpomo");
  CHECK(count("mtpomo", "fge") == base);                 // FGE is a mask, no parameters
  CHECK(count("mtpomo", "carm") - base == 17792);        // the paper's 17.79K
  CHECK(count("mtpomo", "pre_carm") - base == 17792);
  CHECK(count("mtpomo", "fge_prelinear") - base == 33024);   // 33.02K
  CHECK(count("mtpomo", "fge_postlinear") - base == 33024);
  CHECK(count("mvmoe", "carm") == 3699968);
  CHECK(count("mvmoe_light", "carm") == 3716736);
  CHECK(count("reld", "carm") == 1401600);
  CHECK(count("reld", "carm", false) == 1401088);        // CARM w/o IDT
}

TEST_CASE("state-dict names and order are the official ones") {
  for (const auto& [dir, backbone] : {std::pair<const char*, const char*>{"mtpomo", "mtpomo"}, {"mvmoe4e", "mvmoe"},
                                      {"mvmoe4el", "mvmoe_light"}, {"reld_mtl", "reld"}}) {
    std::ifstream in(std::string(NCO_TEST_DATA_DIR) + "/../golden/" + dir + "/model.json");
    const auto golden = nlohmann::json::parse(in);
    ModelConfig c = full_size(backbone);
    c.encoder_layers = golden["model_params"]["encoder_layer_num"].get<int64_t>();
    const auto ours = state_dict(*build_model(c));
    const auto& listed = golden["state_dict"];
    REQUIRE(ours.size() == listed.size());
    for (std::size_t i = 0; i < ours.size(); ++i) {
      CHECK(ours[i].first == listed[i]["name"].get<std::string>());
      CHECK(ours[i].second.sizes().vec() == listed[i]["shape"].get<std::vector<int64_t>>());
    }
    CHECK(parameter_count(*build_model(c)) == golden["param_count"].get<int64_t>());
  }
}

namespace {

// A CVRP batch whose capacity fits everything, so every unvisited node is feasible.
Instance roomy_cvrp() {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(5);
  Instance inst = generate({Protocol::Mvmoe, 20, 200}, Variant::parse("CVRP"), 3, gen);
  return inst;
}

std::shared_ptr<RoutingModelImpl> seeded_model(const ModelConfig& c, uint64_t seed = 1) {
  torch::manual_seed(seed);
  return build_model(c);
}

}  // namespace

TEST_CASE("with every node feasible, PRE and FGE give identical outputs") {
  torch::NoGradGuard no_grad;
  for (const char* backbone : {"mtpomo", "mvmoe", "reld"}) {
    const Instance inst = roomy_cvrp();
    auto pre = seeded_model(small(backbone, "pre"));
    auto fge = seeded_model(small(backbone, "fge"));
    pre->eval();
    fge->eval();
    Env env(inst);
    env.step(env.start_nodes());
    REQUIRE(torch::equal(env.feasible(), env.unvisited()));
    pre->begin(inst, c10::nullopt);
    fge->begin(inst, c10::nullopt);
    CHECK(torch::equal(pre->next_probs(env), fge->next_probs(env)));
  }
}

TEST_CASE("CARM with zero W_gamma and W_beta is W_Q (W_C h_C) attention plus the residual W_C h_C") {
  torch::NoGradGuard no_grad;
  auto model = std::dynamic_pointer_cast<AttentionModelImpl>(seeded_model(small("mtpomo", "carm")));
  model->eval();
  for (const char* name : {"carm_Wgamma", "carm_Wbeta"}) {
    for (auto& p : model->decoder()->named_children()[name]->parameters()) p.zero_();
  }
  auto gen = at::make_generator<at::CPUGeneratorImpl>(3);
  const Instance inst = generate({Protocol::Mvmoe, 20, 0}, Variant::parse("VRPTW"), 2, gen);
  Env env(inst);
  env.step(env.start_nodes());
  model->begin(inst, c10::nullopt);
  const auto probs = model->next_probs(env);

  // The stated form, computed here from the decoder's own layers.
  auto& dec = *model->decoder();
  auto layer = [&](const char* name) { return dec.named_children()[name]->as<torch::nn::LinearImpl>(); };
  const auto& h = model->encoded();
  const auto h_last = h.gather(1, env.current_node().unsqueeze(2).expand({2, env.pomo(), h.size(2)}));
  const auto h_m = layer("carm_Wc")->forward(torch::cat({h_last, env.context(ContextLayout::Mvmoe)}, 2));
  const auto q = reshape_by_heads(layer("Wq")->forward(h_m), 4);
  const auto k = reshape_by_heads(layer("Wk")->forward(h), 4), v = reshape_by_heads(layer("Wv")->forward(h), 4);
  const auto attention = layer("multi_head_combine")->forward(multi_head_attention(q, k, v, additive_mask(env.unvisited())));
  const auto scores = torch::matmul(h_m + attention, h.transpose(1, 2)) / std::sqrt(32.0);
  const auto expected = torch::softmax(10 * torch::tanh(scores) + additive_mask(env.feasible()), 2);
  CHECK(torch::allclose(probs, expected, 0, 1e-6));
}

TEST_CASE("greedy rollouts of every backbone and strategy give feasible tours, no NaN at episode ends") {
  torch::NoGradGuard no_grad;
  for (const auto& backbone : backbone_names()) {
    if (backbone_info(backbone).home != Protocol::Mvmoe) continue;  // RouteFinder's: test_routefinder_models
    for (const auto& strategy : QueryStrategy::preset_names()) {
      DYNAMIC_SECTION(backbone << " " << strategy) {
        auto model = seeded_model(small(backbone, strategy));
        model->eval();
        auto gen = at::make_generator<at::CPUGeneratorImpl>(7);
        const Variant v = Variant::parse(backbone_info(backbone).single_task ? "OVRPLTW" : "OVRPBLTW");
        const Instance inst = generate({Protocol::Mvmoe, 20, 0}, v, 3, gen);
        RolloutOptions o;
        o.gen = gen;
        const Rollout r = rollout(*model, inst, o);
        REQUIRE(torch::isfinite(r.chosen_prob).all().item<bool>());
        REQUIRE((r.chosen_prob > 0).all().item<bool>());
        CHECK(torch::isfinite(r.cost).all().item<bool>());
        SolutionSet sols;
        for (int64_t i = 0; i < 3; ++i) {
          const auto row = r.actions[i][0].contiguous();
          sols.tours.push_back(canonical_tour(std::vector<int64_t>(row.data_ptr<int64_t>(), row.data_ptr<int64_t>() + row.numel())));
          sols.costs.push_back(r.cost[i][0].item<double>());
        }
        for (const auto& rec : check_solutions(inst, sols)) CHECK(rec.feasible);
      }
    }
  }
}

TEST_CASE("teacher forcing replays a rollout with the same probabilities") {
  torch::NoGradGuard no_grad;
  auto model = seeded_model(small("mvmoe", "carm"));
  model->eval();
  const Instance inst = bundled("VRPBLTW", 2);
  const Rollout greedy = rollout(*model, inst);
  RolloutOptions forced;
  forced.forced_actions = greedy.actions;
  const Rollout replay = rollout(*model, inst, forced);
  CHECK(torch::equal(replay.actions, greedy.actions));
  CHECK(torch::allclose(replay.chosen_prob, greedy.chosen_prob, 0, 1e-6));
  CHECK(torch::allclose(replay.cost, greedy.cost));
}

TEST_CASE("sampling is reproducible from the seed and differentiable in training") {
  auto model = seeded_model(small("mvmoe_light", "carm"));
  model->train();
  const Instance inst = bundled("VRPTW", 2);
  RolloutOptions o;
  o.decode = Decode::Sample;
  o.gen = at::make_generator<at::CPUGeneratorImpl>(11);
  const Rollout a = rollout(*model, inst, o);
  o.gen = at::make_generator<at::CPUGeneratorImpl>(11);
  const Rollout b = rollout(*model, inst, o);
  CHECK(torch::equal(a.actions, b.actions));
  const auto loss = -(a.log_prob.mean()) + a.aux_loss;
  loss.backward();
  int64_t with_grad = 0;
  for (const auto& p : model->parameters()) with_grad += p.grad().defined() && p.grad().abs().sum().item<double>() > 0;
  CHECK(with_grad > 10);
  CHECK(a.aux_loss.item<double>() > 0);
}

TEST_CASE("our model files round trip bitwise and reject what does not fit") {
  torch::NoGradGuard no_grad;
  TempDir dir;
  ModelConfig c = small("reld", "carm");
  c.idt = false;
  auto model = seeded_model(c);
  model->eval();
  save_model(dir.file("m.pt"), *model, c);
  const LoadedModel back = load_model(dir.file("m.pt"));
  back.model->eval();
  CHECK(back.config.backbone == "reld");
  CHECK_FALSE(back.config.idt);
  CHECK(back.config.strategy.context == "carm");
  const Instance inst = bundled("OVRPTW", 2);
  CHECK(torch::equal(rollout(*model, inst).chosen_prob, rollout(*back.model, inst).chosen_prob));

  // Wrong dims: the same weights into a wider model.
  ModelConfig wide = c;
  wide.embedding = 64;
  auto other = build_model(wide);
  CHECK_THROWS_WITH(load_state_dict(*other, read_state_dict(dir.file("m.pt")), "m.pt"),
                    Catch::Contains("m.pt: the checkpoint does not fit the model") && Catch::Contains("mis-shaped") &&
                        Catch::Contains("encoder.embedding_depot.weight (file [32, 2], model [64, 2])"));
  // Truncated, and not a checkpoint at all.
  const std::string bytes = read_file(dir.file("m.pt"));
  const auto cut = dir.write("cut.pt", bytes.substr(0, bytes.size() / 2));
  CHECK_THROWS_AS(load_model(cut), DataError);
  const auto junk = dir.write("junk.pt", "this is not a checkpoint");
  CHECK_THROWS_WITH(load_model(junk), Catch::Contains("not a PyTorch zip checkpoint"));
  CHECK_THROWS_WITH(read_state_dict(data_file("mvmoe/CVRP/cvrp50_uniform.pkl")), Catch::Contains("not a PyTorch zip checkpoint"));
}

TEST_CASE("official checkpoints: architecture inferred, wrong backbones rejected by name") {
  const std::string golden = std::string(NCO_TEST_DATA_DIR) + "/../golden/";
  const LoadedModel m = load_official(golden + "mvmoe4e/weights.pt", "mvmoe");
  CHECK(m.config.encoder_layers == 2);
  CHECK(m.config.experts == 4);
  CHECK(m.config.embedding == 128);
  CHECK(parameter_count(*m.model) == 1305984);
  CHECK_THROWS_WITH(load_official(golden + "mvmoe4e/weights.pt", "mtpomo"), Catch::Contains("cannot be a mtpomo model"));
  CHECK_THROWS_WITH(load_official(golden + "mvmoe4e/weights.pt", "mvmoe_light"), Catch::Contains("use --backbone mvmoe"));
  CHECK_THROWS_WITH(load_official(golden + "mtpomo/weights.pt", "reld"), Catch::Contains("not a reld checkpoint"));
  CHECK_THROWS_WITH(load_official(golden + "reld_mtl/weights.pt", "mtpomo"), Catch::Contains("use --backbone reld"));
  // Names that do not fit are listed one by one: an MTPOMO file into a ReLD-shaped model.
  ModelConfig reld = full_size("reld");
  reld.encoder_layers = 2;
  auto target = build_model(reld);
  CHECK_THROWS_WITH(load_state_dict(*target, read_state_dict(golden + "mtpomo/weights.pt"), "mtpomo/weights.pt"),
                    Catch::Contains("missing 5 (decoder.attr_mapping.weight, decoder.feed_forward.W1.weight") &&
                        Catch::Contains("unexpected 8 (encoder.layers.0.addAndNormalization1.norm.weight"));
  const LoadedModel from_checkpoint = load_official(golden + "mtpomo/checkpoint_official.pt", "mtpomo");
  const LoadedModel from_weights = load_official(golden + "mtpomo/weights.pt", "mtpomo");
  const auto a = state_dict(*from_checkpoint.model), b = state_dict(*from_weights.model);
  for (std::size_t i = 0; i < a.size(); ++i) CHECK(torch::equal(a[i].second, b[i].second));
}

TEST_CASE("the official export loads back name for name") {
  TempDir dir;
  const LoadedModel m = load_official(std::string(NCO_TEST_DATA_DIR) + "/../golden/mvmoe4el/weights.pt", "mvmoe_light");
  save_official(dir.file("epoch-1.pt"), *m.model, 1);
  const auto back = read_state_dict(dir.file("epoch-1.pt"));
  const auto ours = state_dict(*m.model);
  REQUIRE(back.size() == ours.size());
  for (std::size_t i = 0; i < ours.size(); ++i) {
    CHECK(back[i].first == ours[i].first);
    CHECK(torch::equal(back[i].second, ours[i].second));
  }
}

TEST_CASE("describe lists the modules and ends with the parameter count") {
  const std::string text = describe(*build_model(full_size("mvmoe", "carm")));
  CHECK(text.find("encoder") != std::string::npos);
  CHECK(text.find("carm_Wc") != std::string::npos);
  CHECK(text.substr(text.rfind("parameters:")) == "parameters: 3699968\n");
}

TEST_CASE("Python's torch.load reads our model files and the official export") {
  if (std::system("/usr/bin/python3 -c 'import torch' > /dev/null 2>&1") != 0) {
    NCO_SKIP(Missing::Tool, "python3-torch is not installed (the torch.load interop check)");
  }
  TempDir dir;
  const std::string golden = std::string(NCO_TEST_DATA_DIR) + "/../golden/mtpomo/weights.pt";
  const LoadedModel m = load_official(golden, "mtpomo");
  save_model(dir.file("ours.pt"), *m.model, m.config);
  save_official(dir.file("epoch-7.pt"), *m.model, 7);
  const std::string script =
      "import collections, torch\n"
      "d = torch.load('" + dir.file("ours.pt") + "')\n"
      "assert d['format'] == 'nco-model' and d['version'] == 1 and 'model.backbone=mtpomo' in d['model_config']\n"
      "o = torch.load('" + dir.file("epoch-7.pt") + "')\n"
      "assert o['epoch'] == 7 and o['problem'] == 'Train_ALL'\n"
      "assert isinstance(o['model_state_dict'], collections.OrderedDict)\n"
      "w = torch.load('" + golden + "')\n"
      "assert list(w) == list(o['model_state_dict']) == list(d['model'])\n"
      "assert all(torch.equal(w[k], o['model_state_dict'][k]) and torch.equal(w[k], d['model'][k]) for k in w)\n"
      "print('torch.load ok')\n";
  const auto script_path = dir.write("check.py", script);
  FILE* pipe = ::popen(("/usr/bin/python3 " + script_path + " 2>&1").c_str(), "r");
  std::string output;
  char buf[512];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) output.append(buf, n);
  ::pclose(pipe);
  CHECK(output == "torch.load ok\n");
}

TEST_CASE("official checkpoints are read for the backbones the registry marks, and others are refused by name") {
  CHECK(official_backbone_names() ==
        std::vector<std::string>{"cada", "mtpomo", "mvmoe", "mvmoe_light", "pomo", "reld", "routefinder"});
  CHECK_THROWS_WITH(load_official("x.pt", "routefinde"), Catch::Contains("official checkpoints are read for cada, mtpomo") &&
                                                            Catch::Contains("routefinder"));
}
