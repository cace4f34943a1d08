// Golden equivalence (tests/golden, outputs of the official Python code for given weights): with
// the official weights, our models give the official probabilities (to 1e-5; measured: within
// 3e-6) and the official greedy tours and scores (to 1e-4; measured: bitwise), with and without
// x8 augmentation; they replay the official sampled tours with the official probabilities; and
// seeded like the official runs, they draw the very same samples and MVMoE-L branches.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "core/strings.h"
#include "models/attention_model.h"
#include "models/checkpoint.h"
#include "models/policy.h"
#include "support/models.h"

using namespace nco;
using namespace nco::model;
using namespace nco::test;
using json = nlohmann::json;

namespace {

struct GoldenModel {
  const char* dir;
  const char* backbone;
};

const GoldenModel kModels[] = {{"mtpomo", "mtpomo"}, {"mvmoe4e", "mvmoe"}, {"reld_mtl", "reld"}, {"mvmoe4el", "mvmoe_light"}};

std::string golden_dir(const std::string& model) { return std::string(NCO_TEST_DATA_DIR) + "/../golden/" + model + "/"; }

json load_cases(const std::string& model) {
  std::ifstream in(golden_dir(model) + "cases.json");
  return json::parse(in);
}

std::vector<int64_t> int_row(const at::Tensor& t) {
  const auto c = t.contiguous();
  return std::vector<int64_t>(c.data_ptr<int64_t>(), c.data_ptr<int64_t>() + c.numel());
}

// MVMoE-L's test-time dense/MoE draws are random by design: replay the recorded ones.
void follow_light_branches(RoutingModelImpl& model, const json& record) {
  if (record["light_gating"].is_null()) return;
  auto* light = dynamic_cast<AttentionModelImpl*>(&model);
  light->decoder()->force_light_branches(record["light_gating"]["branch_per_decoder_call"].get<std::vector<int64_t>>());
}

void check_light_gate(RoutingModelImpl& model, const json& record) {
  if (record["light_gating"].is_null()) return;
  auto* light = dynamic_cast<AttentionModelImpl*>(&model);
  const auto gate = light->decoder()->light_gate();
  const auto want = record["light_gating"]["gate_probs_dense_moe"].get<std::vector<double>>();
  for (int k = 0; k < 2; ++k) CHECK(gate[k].item<double>() == Approx(want[static_cast<std::size_t>(k)]).margin(1e-6));
}

}  // namespace

// Factored decoding (DecoderImpl::set_factored) sums in another order, and fast attention
// (DecoderArithmetic::Fast) rounds otherwise throughout: the same checks hold for both, the
// near-tie allowance included (a tour may differ only where the official one nearly tied).
TEST_CASE("greedy multi-start rollouts reproduce the official tours, scores and probabilities") {
  torch::InferenceMode inference;
  for (const GoldenModel& gm : kModels) {
    const LoadedModel m = load_official(golden_dir(gm.dir) + "weights.pt", gm.backbone);
    m.model->eval();
    const json cases = load_cases(gm.dir);
    for (const auto& [variant, record] : cases["variants"].items()) {
      for (const DecodingMode& mode : decoding_modes()) {
        DYNAMIC_SECTION(gm.dir << " " << variant << mode.label()) {
          const json& g = record["greedy"];
          const Instance inst = bundled(variant, 4);
          follow_light_branches(*m.model, g);
          RolloutOptions options;
          options.factored = mode.factored;
          options.arithmetic = mode.arithmetic;
          const Rollout r = rollout(*m.model, inst, options);
          check_light_gate(*m.model, g);
          CHECK(r.steps == g["step_count"].get<int64_t>());
          REQUIRE(r.cost.size(1) == record["pomo_size"].get<int64_t>());
          for (int64_t i = 0; i < 4; ++i) {
            const auto ui = static_cast<std::size_t>(i);
            INFO("instance " << i);
            CHECK(int_row(r.actions[i].select(1, 1)) == g["start_nodes"][ui].get<std::vector<int64_t>>());
            // Trajectories whose greedy choice had a near-tie may legitimately diverge on round-off.
            const auto gaps = g["min_top2_prob_gap"][ui].get<std::vector<double>>();
            const auto scores = g["scores"][ui].get<std::vector<double>>();
            int64_t diverged = 0;
            for (std::size_t p = 0; p < scores.size(); ++p) {
              const double ours = r.cost[i][static_cast<int64_t>(p)].item<double>();
              if (std::abs(ours - scores[p]) > 1e-4) {
                ++diverged;
                CHECK(gaps[p] < 1e-5);
              }
            }
            CHECK(diverged == 0);
            CHECK(std::get<0>(r.cost[i].min(0)).item<double>() == Approx(g["best_score"][ui].get<double>()).margin(1e-4));
            if (gaps[0] < 1e-5) continue;
            const auto actions = g["actions_pomo0"][ui].get<std::vector<int64_t>>();
            CHECK(int_row(r.actions[i][0]) == actions);
            const auto probs = g["prob_selected_pomo0"][ui].get<std::vector<double>>();
            for (std::size_t t = 0; t < probs.size(); ++t) {
              CHECK(r.chosen_prob[i][0][static_cast<int64_t>(t)].item<double>() == Approx(probs[t]).margin(1e-5));
            }
          }
        }
      }
    }
  }
}

namespace {

// One golden model's x8 checks: one test case per model, so that each stays well inside the
// per-test timeout (Catch2 re-enters a test case once per section: 16 variants x every decoding
// mode).
void check_x8_rollouts(const GoldenModel& gm) {
  torch::InferenceMode inference;
  {
    const LoadedModel m = load_official(golden_dir(gm.dir) + "weights.pt", gm.backbone);
    m.model->eval();
    const json cases = load_cases(gm.dir);
    for (const auto& [variant, record] : cases["variants"].items()) {
      for (const DecodingMode& mode : decoding_modes()) {
        DYNAMIC_SECTION(gm.dir << " " << variant << mode.label()) {
          const json& g = record["aug8"];
          follow_light_branches(*m.model, g);
          RolloutOptions options;
          options.track_near_ties = true;
          options.factored = mode.factored;
          options.arithmetic = mode.arithmetic;
          const Rollout r = rollout(*m.model, augment8(bundled(variant, 4)), options);
          check_light_gate(*m.model, g);
          CHECK(r.steps == g["step_count"].get<int64_t>());
          const auto [best, best_start] = r.cost.min(1);
          const auto per_aug = best.view({8, 4});  // rows aug * 4 + instance
          for (std::size_t i = 0; i < 4; ++i) {
            const auto want = g["best_score_per_aug"][i].get<std::vector<double>>();
            for (std::size_t k = 0; k < 8; ++k) {
              const int64_t row = static_cast<int64_t>(k * 4 + i);
              const double ours = per_aug[static_cast<int64_t>(k)][static_cast<int64_t>(i)].item<double>();
              if (std::abs(ours - want[k]) <= 1e-4) continue;
              // As in the greedy test: a decode may diverge from the official one only through a
              // near-tie that round-off flips (e.g. another BLAS kernel on another CPU). The golden
              // records no x8 gaps, so the tie is measured on our side: if ours is better, our best
              // trajectory diverged, so it must have had one; if worse, the official best one
              // diverged in ours, so some trajectory of the row must have had one.
              const double gap = ours < want[k] ? r.min_top2_gap[row][best_start[row].item<int64_t>()].item<double>()
                                                : r.min_top2_gap[row].min().item<double>();
              INFO("aug " << k << " instance " << i << ": ours " << ours << ", official " << want[k] << ", near-tie gap " << gap);
              CHECK(gap < 1e-5);
            }
          }
        }
      }
    }
  }
}

}  // namespace

TEST_CASE("x8-augmented rollouts reproduce the official best score of every augmentation: MTPOMO") { check_x8_rollouts(kModels[0]); }
TEST_CASE("x8-augmented rollouts reproduce the official best score of every augmentation: MVMoE-4E") { check_x8_rollouts(kModels[1]); }
TEST_CASE("x8-augmented rollouts reproduce the official best score of every augmentation: ReLD-MTL") { check_x8_rollouts(kModels[2]); }
TEST_CASE("x8-augmented rollouts reproduce the official best score of every augmentation: MVMoE-4E-L") { check_x8_rollouts(kModels[3]); }

TEST_CASE("teacher forcing the official sampled tours gives the official probabilities") {
  torch::InferenceMode inference;
  for (const GoldenModel& gm : kModels) {
    const LoadedModel m = load_official(golden_dir(gm.dir) + "weights.pt", gm.backbone);
    m.model->eval();
    const json cases = load_cases(gm.dir);
    for (const auto& [variant, record] : cases["variants"].items()) {
      const json& g = record["sampling"];
      if (!g["light_gating"].is_null()) continue;  // MVMoE-L's gate mean depends on the whole sampled batch
      for (const DecodingMode& mode : decoding_modes()) {
        DYNAMIC_SECTION(gm.dir << " " << variant << mode.label()) {
          const auto actions = g["actions"].get<std::vector<std::vector<int64_t>>>();
          const auto t = static_cast<int64_t>(actions[0].size());
          std::vector<int64_t> flat;
          for (const auto& row : actions) flat.insert(flat.end(), row.begin(), row.end());
          RolloutOptions o;
          o.factored = mode.factored;
          o.arithmetic = mode.arithmetic;
          o.forced_actions = torch::tensor(flat, torch::kLong).view({1, 3, t});
          const Rollout r = rollout(*m.model, bundled(variant, 1), o);
          for (int64_t row = 0; row < 3; ++row) {
            const auto want = g["prob_selected"][static_cast<std::size_t>(row)].get<std::vector<double>>();
            for (std::size_t s = 0; s < want.size() && static_cast<int64_t>(s) < r.steps; ++s) {
              CHECK(r.chosen_prob[0][row][static_cast<int64_t>(s)].item<double>() == Approx(want[s]).margin(1e-5));
            }
            CHECK(r.cost[0][row].item<double>() == Approx(g["scores"][static_cast<std::size_t>(row)].get<double>()).margin(1e-4));
            CHECK(r.log_prob[0][row].item<double>() ==
                  Approx(g["log_prob_sum"][static_cast<std::size_t>(row)].get<double>()).margin(1e-4));
          }
        }
      }
    }
  }
}

TEST_CASE("seeded with the official seed, sampling reproduces the official sampled tours exactly") {
  torch::InferenceMode inference;
  for (const GoldenModel& gm : kModels) {
    const LoadedModel m = load_official(golden_dir(gm.dir) + "weights.pt", gm.backbone);
    m.model->eval();
    const json cases = load_cases(gm.dir);
    const auto seed = cases["case_seed"].get<uint64_t>();
    for (const auto& [variant, record] : cases["variants"].items()) {
      DYNAMIC_SECTION(gm.dir << " " << variant) {
        const json& g = record["sampling"];
        RolloutOptions o;
        o.decode = Decode::Sample;
        o.gen = at::make_generator<at::CPUGeneratorImpl>(seed);  // the official torch.manual_seed(1234)
        const Rollout r = rollout(*m.model, bundled(variant, 1), o);
        for (int64_t row = 0; row < 3; ++row) {
          CHECK(int_row(r.actions[0][row]) == g["actions"][static_cast<std::size_t>(row)].get<std::vector<int64_t>>());
          CHECK(r.cost[0][row].item<double>() == Approx(g["scores"][static_cast<std::size_t>(row)].get<double>()).margin(1e-4));
        }
        if (!g["light_gating"].is_null()) {
          auto* light = dynamic_cast<AttentionModelImpl*>(m.model.get());
          CHECK(light->decoder()->light_branches() ==
                g["light_gating"]["branch_per_decoder_call"].get<std::vector<int64_t>>());
        }
      }
    }
  }
}

TEST_CASE("MVMoE-L's random dense/MoE choices follow from the seed exactly as in the official code") {
  torch::InferenceMode inference;
  const LoadedModel m = load_official(golden_dir("mvmoe4el") + "weights.pt", "mvmoe_light");
  m.model->eval();
  auto* light = dynamic_cast<AttentionModelImpl*>(m.model.get());
  const json cases = load_cases("mvmoe4el");
  const auto seed = cases["case_seed"].get<uint64_t>();
  for (const auto& [variant, record] : cases["variants"].items()) {
    DYNAMIC_SECTION(variant) {
      for (const char* kind : {"greedy", "aug8"}) {
        const json& g = record[kind];
        const Instance inst = std::string(kind) == "greedy" ? bundled(variant, 4) : augment8(bundled(variant, 4));
        RolloutOptions o;
        o.gen = at::make_generator<at::CPUGeneratorImpl>(seed);
        const Rollout r = rollout(*m.model, inst, o);
        CHECK(light->decoder()->light_branches() == g["light_gating"]["branch_per_decoder_call"].get<std::vector<int64_t>>());
        CHECK(r.steps == g["step_count"].get<int64_t>());
        check_light_gate(*m.model, g);
      }
    }
  }
}

namespace {

// The deterministic weights of the official golden check (docs/PROTOCOLS.md §9): parameter j (named_parameters order), element k (row-major):
// s = sin(0.37 k + j) in float64; norm weights 1 + 0.1 s; gates and 1-D tensors 0.1 s; 2-D
// weights s / sqrt(fan_in).
void sine_weights(torch::nn::Module& model) {
  torch::NoGradGuard no_grad;
  int64_t j = 0;
  for (const auto& p : model.named_parameters()) {
    const auto& name = p.key();
    auto& t = p.value();
    const auto k = torch::arange(t.numel(), torch::kFloat64);
    const auto s = torch::sin(0.37 * k + static_cast<double>(j));
    at::Tensor v;
    if (ends_with(name, "norm.weight")) v = 1 + 0.1 * s;
    else if (ends_with(name, "w_gate") || ends_with(name, "w_noise") || t.dim() == 1) v = 0.1 * s;
    else v = s / std::sqrt(static_cast<double>(t.size(1)));
    t.copy_(v.to(torch::kFloat32).view(t.sizes()));
    ++j;
  }
}

struct SineGolden {
  const char* backbone;
  const char* variant;
  double abs_sum, depot[4];
  int64_t top_index[5];
  double top_prob[5];
  double depot_prob;  // < 0: not stated
  double pomo0, score[2], aug[2];
};

// docs/PROTOCOLS.md §9 (official MTLModel and MOEModel, 6 layers, eval, first 2 N=50 instances).
const SineGolden kSine[] = {
    {"mtpomo", "CVRP", 5048.650391, {2.967239, 3.821530, 4.257454, -3.671900}, {49, 25, 3, 33, 21},
     {0.059279, 0.032519, 0.026206, 0.025110, 0.025110}, 8.355150e-04, 21.334087, {20.757185, 26.128361}, {17.735569, 19.788515}},
    {"mtpomo", "VRPTW", 5331.802734, {1.456760, 2.957186, -0.986574, -3.044791}, {20, 30, 33, 3, 31},
     {0.221305, 0.202435, 0.197090, 0.196173, 0.166082}, 1.691496e-02, 26.212166, {24.519285, 18.983879}, {21.331305, 18.426998}},
    {"mtpomo", "OVRPBLTW", 5250.187012, {1.696356, 3.633939, 0.356890, -1.805492}, {39, 16, 10, 37, 42},
     {0.039513, 0.039002, 0.038697, 0.038417, 0.038218}, 1.093439e-02, 16.693102, {14.540119, 15.765992}, {14.540119, 14.099318}},
    {"mvmoe", "CVRP", 5170.843750, {-0.783177, 4.774584, 6.112065, -0.356124}, {37, 34, 27, 14, 3},
     {0.028573, 0.028381, 0.028347, 0.027759, 0.026281}, 2.340795e-04, 28.910519, {28.678646, 50.671001}, {25.794622, 29.614122}},
    {"mvmoe", "VRPTW", 5372.665039, {0.240706, 3.809319, -0.075642, -2.211957}, {0, 31, 33, 30, 3},
     {0.542057, 0.105083, 0.090771, 0.089758, 0.089005}, -1, 37.162994, {33.565495, 27.068737}, {22.452478, 23.213017}},
    {"mvmoe", "OVRPBLTW", 5276.527832, {1.037525, 4.581000, 1.123131, -1.008741}, {30, 29, 1, 16, 7},
     {0.047275, 0.045685, 0.042807, 0.042780, 0.042602}, 1.231178e-02, 19.932524, {17.295286, 15.122538}, {17.295286, 14.669630}},
};

}  // namespace

TEST_CASE("full-size MTPOMO and MVMoE with the official golden check's deterministic weights reproduce the official numbers") {
  torch::InferenceMode inference;
  for (const SineGolden& g : kSine) {
    DYNAMIC_SECTION(g.backbone << " " << g.variant) {
      auto model = std::dynamic_pointer_cast<AttentionModelImpl>(build_model(full_size(g.backbone)));
      sine_weights(*model);
      model->eval();
      const Instance inst = bundled(g.variant, 2);
      Env env(inst);
      model->begin(inst, c10::nullopt);
      const auto& h = model->encoded();
      CHECK(h[0].abs().sum().item<double>() == Approx(g.abs_sum).epsilon(1e-5));
      for (int c = 0; c < 4; ++c) CHECK(h[0][0][c].item<double>() == Approx(g.depot[c]).epsilon(1e-5).margin(1e-5));
      env.step(env.start_nodes());
      const auto probs = model->next_probs(env)[0][0];
      const auto [top_p, top_i] = probs.topk(5);
      for (int r = 0; r < 5; ++r) {
        CHECK(top_p[r].item<double>() == Approx(g.top_prob[r]).margin(2e-6));
        // Equal probabilities (CVRP's 4th and 5th) may come in either order.
        if (r + 1 < 5 && std::abs(g.top_prob[r] - g.top_prob[r + 1]) < 1e-6) continue;
        if (r > 0 && std::abs(g.top_prob[r] - g.top_prob[r - 1]) < 1e-6) continue;
        CHECK(top_i[r].item<int64_t>() == g.top_index[r]);
      }
      if (g.depot_prob >= 0) CHECK(probs[0].item<double>() == Approx(g.depot_prob).epsilon(1e-4));
      const Rollout r = rollout(*model, inst);
      CHECK(r.cost[0][0].item<double>() == Approx(g.pomo0).margin(1e-4));
      for (int i = 0; i < 2; ++i) CHECK(std::get<0>(r.cost[i].min(0)).item<double>() == Approx(g.score[i]).margin(1e-4));
      const auto aug = std::get<0>(rollout(*model, augment8(inst)).cost.min(1)).view({8, 2});
      for (int i = 0; i < 2; ++i) CHECK(std::get<0>(aug.select(1, i).min(0)).item<double>() == Approx(g.aug[i]).margin(1e-4));
    }
  }
}
