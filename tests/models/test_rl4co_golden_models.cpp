// RF-TE against the official RouteFinderPolicy (ai4co/routefinder 1abcb76 on rl4co 7a15396,
// ../shared/golden/routefinder/model): the official random-init state dict read by our
// official-checkpoint reader (plain, and wrapped as a Lightning checkpoint), then on the env
// goldens' instances of CVRP, VRPTW, OVRPBLTW and VRPMBL:
//  * the encoder output of instance 0 (1e-5);
//  * the first decoding step's raw pointer logits and mask (1e-5);
//  * a greedy decode from the depot: actions exactly, log-likelihood (1e-5 relative) and reward (1e-5);
//  * the POMO multi-start greedy decode (20 starts): actions exactly, rewards (1e-5);
//  * x8 dihedral augmentation: every start's reward (1e-5), the best per augmentation and overall.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>

#include <filesystem>
#include <set>

#include "core/atomic_file.h"
#include "envs/env.h"
#include "models/checkpoint.h"
#include "models/decoder.h"
#include "models/policy.h"
#include "models/cada_model.h"
#include "models/routefinder_model.h"
#include "support/models.h"
#include "support/rl4co_golden.h"
#include "support/skip.h"
#include "support/temp_dir.h"

using namespace nco;
using namespace nco::model;
using namespace nco::test;

namespace {

std::string rf_golden() { return std::string(NCO_SHARED_DIR) + "/golden/routefinder/"; }
const char* const kModelVariants[] = {"CVRP", "VRPTW", "OVRPBLTW", "VRPMBL"};

at::Tensor float_tensor(const json& rows) {
  std::vector<float> flat;
  std::vector<int64_t> shape;
  const json* level = &rows;
  while (level->is_array()) {
    shape.push_back(static_cast<int64_t>(level->size()));
    level = &(*level)[0];
  }
  std::function<void(const json&)> walk = [&](const json& v) {
    if (v.is_array()) {
      for (const auto& x : v) walk(x);
    } else {
      flat.push_back(as_float(v));
    }
  };
  walk(rows);
  return torch::tensor(flat).view(shape);
}

at::Tensor long_tensor(const json& rows) { return float_tensor(rows).to(torch::kLong); }

double max_abs_diff(const at::Tensor& a, const at::Tensor& b) {
  return (a.to(torch::kFloat64) - b.to(torch::kFloat64)).abs().max().item<double>();
}

// Pads the time axis (dim 2 or the last) with depot visits to `t` steps.
at::Tensor pad_steps(const at::Tensor& x, int64_t t) { return torch::constant_pad_nd(x, {0, t - x.size(-1)}, 0); }

void check_rf_te(RoutingModelImpl& model, const std::string& variant, const DecodingMode& mode) {
  // Factored decoding (DecoderImpl::set_factored) and fast attention (DecoderArithmetic::Fast)
  // must pass the same checks: the direct steps below and the rollouts.
  model.light_decoder().set_factored(mode.factored);
  model.light_decoder().set_arithmetic(mode.arithmetic);
  RolloutOptions options;
  options.factored = mode.factored;
  options.arithmetic = mode.arithmetic;
  const json env_file = read_json(rf_golden() + "env/" + variant + ".json");
  const json g = read_json(rf_golden() + "model/" + variant + ".json");
  const Instance batch = golden_instance(env_file);
  auto& rf = dynamic_cast<RouteFinderModelImpl&>(model);
  torch::InferenceMode inference;
  model.eval();

  // Encoder and first step, from the depot with one trajectory per instance.
  EnvOptions one;
  one.multi_start = false;
  one.pomo_size = 1;
  Env env(batch, one);
  model.begin(batch, c10::nullopt);
  const double enc_err = max_abs_diff(rf.encoded()[0], float_tensor(g["encoder_instance0"]["hidden"]));
  INFO(variant << ": encoder output within " << enc_err);
  CHECK(enc_err <= 1e-5);
  rf.decoder()->record_logits(true);
  auto probs = model.next_probs(env);
  const double logit_err = max_abs_diff(rf.decoder()->last_logits().select(1, 0), float_tensor(g["first_step"]["logits_raw"]));
  INFO(variant << ": first-step logits within " << logit_err);
  CHECK(logit_err <= 1e-5);
  CHECK(torch::equal(env.feasible().select(1, 0), long_tensor(g["first_step"]["mask"]).to(torch::kBool)));
  rf.decoder()->record_logits(false);

  // Greedy from the depot: the model chooses the first customer too.
  std::vector<at::Tensor> chosen, logp;
  while (!env.done()) {
    const auto a = probs.argmax(2);
    logp.push_back(probs.gather(2, a.unsqueeze(2)).squeeze(2).log());
    env.step(a);
    if (!env.done()) probs = model.next_probs(env);
  }
  const auto actions = env.actions().select(1, 0).slice(1, 1);  // without the initial depot
  const auto want_actions = long_tensor(g["greedy"]["actions_padded"]);
  const int64_t t = std::max(actions.size(1), want_actions.size(1));
  CHECK(torch::equal(pad_steps(actions, t), pad_steps(want_actions, t)));
  const auto log_likelihood = torch::stack(logp, 1).select(2, 0).sum(1);
  // A sum of ~20 log-probabilities: relative (measured 3e-7).
  const auto want_ll = float_tensor(g["greedy"]["log_likelihood"]);
  CHECK(max_abs_diff(log_likelihood, want_ll) <= 1e-5 * want_ll.abs().max().item<double>());
  CHECK(max_abs_diff(-env.cost().select(1, 0), float_tensor(g["greedy"]["reward"])) <= 1e-5);

  // POMO multi-start greedy over the 20 customers.
  const json& ms = g["multistart_greedy"];
  const Rollout r = rollout(model, batch, options);
  REQUIRE(r.actions.size(1) == ms["num_starts"].get<int64_t>());
  CHECK(torch::equal(r.actions.select(2, 1), long_tensor(ms["start_nodes"])));
  const auto ms_actions = r.actions.slice(2, 1);
  const auto ms_want = long_tensor(ms["actions_padded"]);
  const int64_t tm = std::max(ms_actions.size(2), ms_want.size(2));
  const auto differing = (pad_steps(ms_actions, tm) != pad_steps(ms_want, tm)).any(2).sum().item<int64_t>();
  INFO(variant << ": multi-start tours that differ: " << differing);
  CHECK(differing == 0);
  CHECK(max_abs_diff(-r.cost, float_tensor(ms["reward"])) <= 1e-5);
  CHECK(max_abs_diff(std::get<0>((-r.cost).max(1)), float_tensor(ms["max_reward"])) <= 1e-5);

  // x8: rows k*B + b of augment8 are augmentation k of instance b.
  const json& aug = g["multistart_greedy_aug8"];
  const Rollout ra = rollout(model, augment8(batch), options);
  const auto rewards = (-ra.cost).view({8, batch.batch(), -1}).transpose(0, 1);  // [B, 8, S]
  const double aug_err = max_abs_diff(rewards, float_tensor(aug["reward"]));
  INFO(variant << ": x8 per-start rewards within " << aug_err);
  CHECK(aug_err <= 1e-5);
  CHECK(max_abs_diff(std::get<0>(rewards.max(2)), float_tensor(aug["max_reward_per_aug"])) <= 1e-5);
  CHECK(max_abs_diff(std::get<0>(rewards.amax(2).max(1)), float_tensor(aug["max_aug_reward"])) <= 1e-5);
}

}  // namespace

TEST_CASE("RF-TE with the official weights reproduces the official RouteFinderPolicy", "[models][golden]") {
  const std::string weights = rf_golden() + "model/rf_te_seed1234_state_dict.pt";
  if (!std::filesystem::exists(weights)) NCO_SKIP(Missing::Data, "no official RF-TE goldens at " + rf_golden());
  const LoadedModel m = load_official(weights, "routefinder");
  CHECK(parameter_count(*m.model) == 1677824);
  CHECK(m.config.norm == "rms");
  CHECK(m.config.encoder_layers == 6);
  CHECK(m.config.ff_hidden == 512);
  for (const char* variant : kModelVariants) {
    for (const DecodingMode& mode : decoding_modes()) {
      DYNAMIC_SECTION(variant << mode.label()) { check_rf_te(*m.model, variant, mode); }
    }
  }
}

TEST_CASE("an RF-TE Lightning checkpoint (policy.-prefixed state_dict) imports and exports to the plain state dict",
          "[models][golden]") {
  const std::string weights = rf_golden() + "model/rf_te_seed1234_state_dict.pt";
  if (!std::filesystem::exists(weights)) NCO_SKIP(Missing::Data, "no official RF-TE goldens at " + rf_golden());
  const LoadedModel plain = load_official(weights, "routefinder");
  TempDir dir;
  // A Lightning-shaped file: {'state_dict': {'policy.<name>': tensor}, 'epoch': 0, ...}.
  const std::string lightning = dir.file("rf.ckpt");
  {
    io::TorchArchiveWriter w;
    auto& p = w.pickle();
    p.empty_dict().mark();
    p.str("epoch").integer(7);
    p.str("state_dict").empty_dict().mark();
    for (const auto& [name, t] : state_dict(*plain.model)) {
      p.str("policy." + name);
      write_tensor(w, t);
    }
    p.setitems();
    p.str("hyper_parameters").empty_dict();
    p.setitems();
    write_file_atomic(lightning, w.finish("rf"));
  }
  const LoadedModel from_lightning = load_official(lightning, "routefinder");
  const std::string exported = dir.file("rf_plain.pt");
  save_official(exported, *from_lightning.model);
  const NamedTensors back = read_state_dict(exported);
  const NamedTensors original = read_state_dict(weights);
  REQUIRE(back.size() == original.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    CHECK(back[i].first == original[i].first);
    CHECK(torch::equal(back[i].second, original[i].second));
  }
}

// CaDA against the official VRPModel (CIAM-Group/CaDA d528f61, folder 100/;
// ../shared/golden/cada/model): the official random-init state dict through our reader (which
// decodes as the official code does, the boolean mask added to the glimpse scores), on the 16
// variants' instances. CaDA's sparse branch keeps the top 10 of 21 scores per query; the gap at
// that boundary is down to 1e-7 and less, so round-off may flip a selection and change an
// instance's embeddings by ~1e-3. So: a difference is allowed only on an instance the goldens
// mark as top-k fragile (its smallest official top-k margin under 1e-6: 17 of 64), or on a row
// where even the official code decodes otherwise when the batch changes; everything else must
// be the official value. Compared: the prompt, instance 0's encoder output, the first model step's
// raw logits (the 4 full records) and log-probabilities, the multi-start tours and rewards, the
// x8 scores. Measured: 2 instances differ (VRPL and OVRPBTW instance 1, margins 1.6e-7), both
// fragile; every other value within the tolerances below (encoder 2e-6, logits 7e-7).
namespace {

std::string cada_golden() { return std::string(NCO_SHARED_DIR) + "/golden/cada/"; }

std::set<std::pair<int64_t, int64_t>> fragile_starts(const json& robustness) {
  std::set<std::pair<int64_t, int64_t>> out;
  for (const char* key : {"torch_batch1_rows_other_actions_b_s"}) {
    for (const auto& bs : robustness[key]) out.insert({bs[0].get<int64_t>(), bs[1].get<int64_t>()});
  }
  for (const auto& bs : robustness["float64_free_decode"]["multistart_mismatch_b_s"]) {
    out.insert({bs[0].get<int64_t>(), bs[1].get<int64_t>()});
  }
  return out;
}

constexpr double kFragileMargin = 1e-6;

void check_cada(RoutingModelImpl& model, const std::string& variant, const json& robustness, const DecodingMode& mode) {
  // Factored decoding (DecoderImpl::set_factored) and fast attention (DecoderArithmetic::Fast)
  // must pass the same checks: the direct steps below and the rollouts.
  model.light_decoder().set_factored(mode.factored);
  model.light_decoder().set_arithmetic(mode.arithmetic);
  RolloutOptions options;
  options.factored = mode.factored;
  options.arithmetic = mode.arithmetic;
  const json env_file = read_json(cada_golden() + "env/" + variant + ".json");
  const json g = read_json(cada_golden() + "model/" + variant + ".json");
  const Instance batch = golden_instance(env_file);
  auto& cada = dynamic_cast<CadaModelImpl&>(model);
  torch::InferenceMode inference;
  model.eval();
  const auto margins = g["multistart_greedy"]["encoder_topk_min_margin"].get<std::vector<double>>();
  auto fragile_instance = [&](int64_t b) { return margins[static_cast<std::size_t>(b)] < kFragileMargin; };

  CHECK(max_abs_diff(cada.prompt(batch)[0][0], float_tensor(g["encoder_instance0"]["prompt"])) <= 1e-5);
  model.begin(batch, c10::nullopt);
  const double enc_err = max_abs_diff(cada.encoded()[0], float_tensor(g["encoder_instance0"]["hidden"]));
  INFO(variant << ": encoder output of instance 0 within " << enc_err);
  CHECK((enc_err <= 1e-5 || fragile_instance(0)));

  // The first model-decoded step, after the forced POMO starts.
  Env env(batch);
  env.step(env.start_nodes());
  cada.decoder()->record_logits(true);
  const auto logp = model.next_probs(env).log();
  cada.decoder()->record_logits(false);
  if (g["first_step"].contains("logits_raw")) {  // the full records
    const auto want = float_tensor(g["first_step"]["logits_raw"]);
    for (int64_t b = 0; b < batch.batch(); ++b) {
      const double err = max_abs_diff(cada.decoder()->last_logits()[b], want[b]);
      INFO(variant << ": instance " << b << ": first-step logits within " << err);
      CHECK((err <= 1e-5 || fragile_instance(b)));
    }
  }
  const auto want_logp = float_tensor(g["first_step"]["logprobs"]);
  const auto feasible = long_tensor(g["first_step"]["mask"]).to(torch::kBool);
  CHECK(torch::equal(env.feasible(), feasible));
  std::set<int64_t> differing;
  for (int64_t b = 0; b < batch.batch(); ++b) {
    const double lp_err = max_abs_diff(logp[b].masked_select(feasible[b]), want_logp[b].masked_select(feasible[b]));
    if (lp_err <= 1e-5) continue;
    INFO(variant << ": instance " << b << ": first-step log-probabilities off by " << lp_err << "; official top-k margin "
                 << margins[static_cast<std::size_t>(b)]);
    CHECK(fragile_instance(b));
    differing.insert(b);
  }

  const json& ms = g["multistart_greedy"];
  const Rollout r = rollout(model, batch, options);
  const auto ours = r.actions.slice(2, 1);
  const auto want = long_tensor(ms["actions"]);
  const int64_t t = std::max(ours.size(2), want.size(2));
  const auto row_differs = (pad_steps(ours, t) != pad_steps(want, t)).any(2);
  const auto batch_fragile = fragile_starts(robustness);
  for (int64_t b = 0; b < row_differs.size(0); ++b) {
    for (int64_t s = 0; s < row_differs.size(1); ++s) {
      if (!row_differs[b][s].item<bool>()) {
        const double want_reward = as_float(ms["reward"][static_cast<std::size_t>(b)][static_cast<std::size_t>(s)]);
        CHECK(std::abs(-r.cost[b][s].item<double>() - want_reward) <= 1e-5);
        continue;
      }
      INFO(variant << ": instance " << b << ", start " << s << " decodes otherwise");
      CHECK((batch_fragile.count({b, s}) == 1 || differing.count(b) == 1));
    }
  }

  // x8, the official Tester's score: the best over augmentations and starts.
  const json& aug = g["multistart_greedy_aug8"];
  const Rollout ra = rollout(model, augment8(batch), options);
  const auto rewards = (-ra.cost).view({8, batch.batch(), -1}).transpose(0, 1);  // [B, 8, S]
  const auto scores = -std::get<0>(rewards.amax(2).max(1));
  const auto want_scores = float_tensor(aug["aug_score"]);
  for (int64_t b = 0; b < batch.batch(); ++b) {
    const double err = std::abs(scores[b].item<double>() - want_scores[b].item<double>());
    const auto aug_margins = aug["encoder_topk_min_margin"][static_cast<std::size_t>(b)].get<std::vector<double>>();
    INFO(variant << ": instance " << b << ": x8 score off by " << err << "; smallest official top-k margin "
                 << *std::min_element(aug_margins.begin(), aug_margins.end()));
    CHECK((err <= 1e-5 || *std::min_element(aug_margins.begin(), aug_margins.end()) < kFragileMargin));
  }
}

}  // namespace

TEST_CASE("CaDA with the official weights reproduces the official VRPModel", "[models][golden]") {
  const std::string weights = cada_golden() + "model/cada_seed1234_state_dict.pt";
  if (!std::filesystem::exists(weights)) NCO_SKIP(Missing::Data, "no official CaDA goldens at " + cada_golden());
  const LoadedModel m = load_official(weights, "cada");
  CHECK(parameter_count(*m.model) == 3421488);
  CHECK(m.config.strategy.mask == AttentionMask::FeasibleBias);
  const json robustness = read_json(cada_golden() + "model/robustness.json");
  const json index = read_json(cada_golden() + "env/index.json");
  for (const json& entry : index["variants"]) {
    const auto variant = entry["variant"].get<std::string>();
    for (const DecodingMode& mode : decoding_modes()) {
      DYNAMIC_SECTION(variant << mode.label()) {
        check_cada(*m.model, variant, robustness["variants"][variant], mode);
      }
    }
  }
}
