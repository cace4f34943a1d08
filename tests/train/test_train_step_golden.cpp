// The training step against the official one: one official Trainer._train_one_batch each for
// MTPOMO, ReLD-MTL and MVMoE-4E on CVRP, VRPTW and OVRPBLTW, 4 published N=50 instances, Adam lr
// 1e-4 / weight decay 1e-6; the handed cases (../shared/golden/train_step: seed 777, the files'
// first instances) and our own, made with the same official driver (tests/golden/train_step:
// seed 2025, instances 8-11).
//
// Two checks per case, both through the trainer's own code (train/train_step.h):
//  * seeded: our generator seeded like the official torch.manual_seed(777), one sampling step
//    draws the official tours; this holds wherever our draws (multinomial sampling and MVMoE's
//    gating noise, interleaved) consume the stream exactly as the official code does;
//  * teacher-forced (MTPOMO and ReLD, which draw nothing but the samples): replaying the official
//    tours gives the official probabilities, loss, gradients and post-Adam weights.
// Each with the official operations and with factored decoding (train.factored_decoding); the
// teacher-forced check also with the glimpse's fused kernels (train.fast_attention).
// Tolerances: each is derived below from the float32 arithmetic of the quantity it bounds (the
// two implementations run the same operations, their sums in other orders); NCO_TRACE=1 prints
// the measured figures. Elementwise checks run where the full tensors are kept.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "models/checkpoint.h"
#include "models/fast_decoder.h"
#include "models/policy.h"
#include "support/models.h"
#include "support/skip.h"
#include "train/train_step.h"

using namespace nco;
using namespace nco::test;
using json = nlohmann::json;

namespace {

struct StepModel {
  const char* dir;       ///< golden folder
  const char* backbone;  ///< ours
  bool draws_beyond_sampling;  ///< MVMoE's noisy gating: teacher forcing would change the noise
};
const StepModel kModels[] = {{"mtpomo", "mtpomo", false}, {"reld_mtl", "reld", false}, {"mvmoe4e", "mvmoe", true}};
const char* const kProblems[] = {"CVRP", "VRPTW", "OVRPBLTW"};

std::string shared_golden() { return std::string(NCO_SHARED_DIR) + "/golden/"; }

/// A folder of official steps for one seed (and the instances its records name).
struct CaseSet {
  std::string root;
  uint64_t seed;
};
std::vector<CaseSet> case_sets() {
  return {{shared_golden() + "train_step/", 777}, {std::string(NCO_SOURCE_DIR) + "/tests/golden/train_step/", 2025}};
}

// float32's unit round-off, 2^-24.
constexpr double kU = 5.9604644775390625e-8;

// Two float32 implementations of the same sum of n terms, added in other orders. Rounding errors
// of a long sum behave like a random walk (Higham & Mary, SIAM J. Sci. Comput. 41, 2019): each
// implementation's error has a standard deviation of about sqrt(n) u relative to the sum of the
// terms' magnitudes, the difference of two such errors sqrt(2 n) u; three standard deviations
// bound it. Every tolerance below is this bound for the number of terms its quantity sums.
double sum_tolerance(int64_t terms) { return 3 * std::sqrt(2.0 * static_cast<double>(terms)) * kU; }

/// The sizes a step's sums run over.
struct StepShape {
  int64_t instances, trajectories, steps, nodes, embedding;
  /// A gradient element sums every instance's every trajectory's every step and, through the
  /// encoder, every node: B P T (N + 1) terms (4 x 50 x ~65 x 51 here: about 2e-4).
  double gradient_tolerance() const { return sum_tolerance(instances * trajectories * steps * nodes); }
  /// The loss (and the score) averages B P trajectories of T steps each: B P T terms (~3e-5).
  double loss_tolerance() const { return sum_tolerance(instances * trajectories * steps); }
  /// A probability is a softmax of logits C tanh(s), C = 10, |d tanh| <= 1, and |dp| <= |dlogit|
  /// / 2 for the softmax; s is a d-term product of vectors that the encoder's and the glimpse's
  /// sums over N + 1 nodes made: C / 2 x the bound for d (N + 1) terms (~1e-4 absolute).
  double probability_tolerance() const { return 10.0 / 2 * sum_tolerance(embedding * nodes); }
};

json read_json(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

// The official trainer's optimizer: Adam, coupled weight decay, no gradient clipping, raw rewards.
train::TrainConfig official_train_config(const json& record) {
  train::TrainConfig t;
  t.optimizer = "adam";
  t.lr = record["optimizer"]["optimizer"]["lr"].get<double>();
  t.weight_decay = record["optimizer"]["optimizer"]["weight_decay"].get<double>();
  t.grad_clip.reset();
  t.reward_normalization = "none";
  return t;
}

at::Tensor int_tensor3(const json& rows) {
  const auto b = static_cast<int64_t>(rows.size()), p = static_cast<int64_t>(rows[0].size()),
             t = static_cast<int64_t>(rows[0][0].size());
  std::vector<int64_t> flat;
  flat.reserve(static_cast<std::size_t>(b * p * t));
  for (const auto& inst : rows)
    for (const auto& tour : inst) {
      REQUIRE(static_cast<int64_t>(tour.size()) == t);
      for (const auto& v : tour) flat.push_back(v.get<int64_t>());
    }
  return torch::tensor(flat, torch::kLong).view({b, p, t});
}

at::Tensor float_tensor3(const json& rows) {
  const auto b = static_cast<int64_t>(rows.size()), p = static_cast<int64_t>(rows[0].size()),
             t = static_cast<int64_t>(rows[0][0].size());
  std::vector<double> flat;
  for (const auto& inst : rows)
    for (const auto& tour : inst)
      for (const auto& v : tour) flat.push_back(v.get<double>());
  return torch::tensor(flat, torch::kFloat64).view({b, p, t});
}

std::map<std::string, at::Tensor> by_name(const model::NamedTensors& tensors) {
  std::map<std::string, at::Tensor> out;
  for (const auto& [name, t] : tensors) out[name] = t;
  return out;
}

// Copies of the weights (state_dict's tensors are the live parameters).
std::map<std::string, at::Tensor> snapshot(const model::RoutingModelImpl& m) {
  std::map<std::string, at::Tensor> out;
  for (const auto& [name, t] : model::state_dict(m)) out[name] = t.detach().clone();
  return out;
}

double relative(double ours, double theirs) { return std::abs(ours - theirs) / std::max(std::abs(theirs), 1e-30); }

// Our step's tours (padded with the depot after a trajectory ends, as the official
// selected_node_list is) against the official ones.
void check_tours(const at::Tensor& ours, const at::Tensor& theirs) {
  REQUIRE(ours.size(0) == theirs.size(0));
  REQUIRE(ours.size(1) == theirs.size(1));
  const int64_t t = std::max(ours.size(2), theirs.size(2));
  const auto pad = [t](const at::Tensor& x) { return torch::constant_pad_nd(x, {0, t - x.size(2)}, 0); };
  const auto differing = (pad(ours) != pad(theirs)).any(2).sum().item<int64_t>();
  CHECK(differing == 0);
}

// Parameters whose true gradient is zero: a bias added to every node right before an instance
// norm, which subtracts it again. Their gradients are round-off (~1e-7 against a largest norm of
// ~10 here) and differ between any two implementations; Adam's first step scales every gradient
// to about lr, so their updates take an arbitrary sign. They are recognised from the official
// norms: below 1e-5 of the largest (every real gradient here is above 1e-3 of it).
bool round_off_gradient(double norm, double largest) { return norm < 1e-5 * largest; }

// Gradients (norms, and elements against their tensor's largest, which stands in for the sum of
// magnitudes) agree to StepShape::gradient_tolerance (about 2e-4 here). Measured worst
// (NCO_TRACE=1, 2026-12-20): norms 1.2e-5 (MTPOMO CVRP, seed 777, the first encoder layer's Wv,
// whose gradient cancels most), elements 1.8e-5 (MVMoE-4E VRPTW, seed 777) and 1.4e-5 (MTPOMO
// VRPTW, seed 2025). One case has a tie: in ReLD-MTL's VRPTW step one decoder feed-forward unit (393) gets a pre-activation of
// exactly 0.0 in our forward at one step, so its ReLU passes no gradient there while the official
// value falls just above 0. That token's contribution (2.4e-5 absolute on the unit's W1 row, 7.6e-4
// of W1's largest element) and what it feeds upstream are the whole difference there; its
// gradient norms still agree to 5e-6. With the glimpse's fused kernels (train.fast_attention,
// whose forward differs from the official one by ~1e-6 rather than ~1e-7) the same happens in
// ReLD-MTL's VRPTW step of seed 2025: one unit (253) of the decoder feed-forward's W1 differs by
// 3.4e-4 of W1's largest gradient, every other row of W1 by at most 4.6e-7 (measured 2026-12-23);
// its gradient norms agree to 2e-6.
double elementwise_grad_tolerance(const std::string& case_name, bool fast, double derived) {
  if (case_name == "reld_mtl VRPTW seed 777" || (fast && case_name == "reld_mtl VRPTW seed 2025")) return 1e-3;
  return derived;
}

// The probabilities, loss, score, gradients and updated weights of a step whose tours are the
// official ones. `before`: the weights before the step.
void check_step(model::RoutingModelImpl& m, const std::map<std::string, at::Tensor>& before, const train::StepStats& stats,
                const model::Rollout& r, const json& g, const train::TrainConfig& tc, const std::string& case_dir,
                const std::string& case_name, int64_t nodes, bool fast = false) {
  const StepShape shape{r.actions.size(0), r.actions.size(1), r.actions.size(2), nodes, m.config().embedding};
  const double grad_tol = shape.gradient_tolerance(), loss_tol = shape.loss_tolerance();
  const auto want_probs = float_tensor3(g["step_probs"]);
  const int64_t t = std::min(want_probs.size(2), r.chosen_prob.size(2));
  const double prob_err = (r.chosen_prob.detach().slice(2, 0, t).to(torch::kFloat64) - want_probs.slice(2, 0, t))
                              .abs().max().item<double>();
  INFO("largest probability difference " << prob_err);
  CHECK(prob_err <= shape.probability_tolerance());
  INFO("loss " << stats.loss << ", official " << g["returned_loss"].get<double>());
  CHECK(relative(stats.loss, g["returned_loss"].get<double>()) <= loss_tol);
  CHECK(relative(-stats.best_reward, g["returned_score"].get<double>()) <= loss_tol);
  if (g.contains("aux_loss") && !g["aux_loss"].is_null()) {
    CHECK(relative(stats.aux_loss, g["aux_loss"].get<double>()) <= loss_tol);
  }

  const auto params = by_name(model::state_dict(m));
  double largest = 0;
  for (const auto& [name, norm] : g["grad_norms"].items()) largest = std::max(largest, norm.get<double>());
  const double adam_step = tc.lr * (1 + 1e-3);  // the most a first Adam step moves one weight
  double worst_grad = 0, worst_sum = 0;
  std::string worst_grad_name, worst_sum_name;
  for (const auto& [name, norm] : g["grad_norms"].items()) {
    REQUIRE(params.count(name) == 1);
    const auto& p = params.at(name);
    const double ours = p.grad().defined() ? p.grad().norm().item<double>() : 0.0;
    const double ours_sum = p.to(torch::kFloat64).sum().item<double>();
    const double want_sum = g["param_sums_after"][name].get<double>();
    if (round_off_gradient(norm.get<double>(), largest)) {
      INFO(name << ": official gradient norm " << norm.get<double>() << " is round-off; ours " << ours);
      CHECK(round_off_gradient(ours, largest));
      CHECK(std::abs(ours_sum - want_sum) <= 2 * adam_step * static_cast<double>(p.numel()));
      continue;
    }
    const double err = relative(ours, norm.get<double>());
    if (err > worst_grad) worst_grad = err, worst_grad_name = name;
    // A sum near zero has no relative scale; measure against the sum of magnitudes instead.
    const double scale = std::max(std::abs(want_sum), p.abs().to(torch::kFloat64).sum().item<double>());
    const double sum_err = std::abs(ours_sum - want_sum) / scale;
    if (sum_err > worst_sum) worst_sum = sum_err, worst_sum_name = name;
  }
  INFO("worst gradient norm " << worst_grad_name << ": " << worst_grad << "; worst parameter sum " << worst_sum_name
                              << ": " << worst_sum);
  CHECK(worst_grad <= grad_tol);
  // A weight whose gradient is resolved moves by lr in the same direction in both (Adam's first
  // step), so the two agree to the float32 rounding of w - lr: 2 u relative; one whose direction
  // round-off may decide (below 1 % of its tensor's largest gradient) may differ by 2 lr. Summed:
  // 2 u of the sum of magnitudes plus 2 lr for each such weight whose sign flips. Up to a sixth
  // of the weights are unresolved here, and lr = 1e-4 against weights of mean magnitude ~0.05,
  // so a sign flip of one in 200 of them reaches 1e-5 of the magnitudes (measured: 4e-7).
  CHECK(worst_sum <= 1e-5);

  // NCO_TRACE=1: the measured figures, for the record.
  if (std::getenv("NCO_TRACE")) {
    std::printf("%s: probabilities %.3g, loss %.3g, gradient norms %.3g, parameter sums %.3g\n", case_name.c_str(), prob_err,
                relative(stats.loss, g["returned_loss"].get<double>()), worst_grad, worst_sum);
  }
  if (!g["files"].contains("grads")) return;
  const auto grads = by_name(model::read_state_dict(case_dir + g["files"]["grads"].get<std::string>()));
  const auto after = by_name(model::read_state_dict(case_dir + g["files"]["after_adam"].get<std::string>()));
  const double element_tol = elementwise_grad_tolerance(case_name, fast, grad_tol);
  double worst_g = 0, worst_w = 0;
  int64_t unresolved = 0, elements = 0;
  std::string worst_g_name, worst_w_name;
  for (const auto& [name, p] : params) {
    if (!p.requires_grad()) continue;
    REQUIRE(grads.count(name) == 1);
    REQUIRE(after.count(name) == 1);
    const auto& want_grad = grads.at(name);
    const auto& want_w = after.at(name);
    const auto ours_grad = p.grad().defined() ? p.grad() : torch::zeros_like(p);
    const auto w_diff = (p - want_w).abs();
    if (round_off_gradient(want_grad.norm().item<double>(), largest)) {
      INFO(name << ": round-off gradient; each weight within one Adam step of the official, and of its start");
      CHECK(w_diff.max().item<double>() <= 2 * adam_step);
      CHECK((p - before.at(name)).abs().max().item<double>() <= adam_step);
      continue;
    }
    const double g_max = want_grad.abs().max().item<double>();
    const double g_err = (ours_grad - want_grad).abs().max().item<double>() / g_max;
    if (g_err > worst_g) worst_g = g_err, worst_g_name = name;
    // Adam's first step moves a weight by lr * g / (|g| + eps): by lr, in the gradient's
    // direction, wherever |g| is well above the gradient's error (at most ~2e-4 of the tensor's
    // largest, 1e-3 at the tie): the elements above 1 % of it. Those weights must agree to float32
    // rounding; the others, whose direction round-off may decide, only within two Adam steps.
    const auto resolved = want_grad.abs() >= 0.01 * g_max;
    unresolved += (~resolved).sum().item<int64_t>();
    elements += p.numel();
    const double w_err = w_diff.masked_select(resolved).max().item<double>() / want_w.abs().max().item<double>();
    if (w_err > worst_w) worst_w = w_err, worst_w_name = name;
    const auto loose = w_diff.masked_select(~resolved);
    CHECK((loose.numel() == 0 || loose.max().item<double>() <= 2 * adam_step));
  }
  INFO("full tensors: largest gradient difference " << worst_g << " (" << worst_g_name << "), largest weight difference "
                                                    << worst_w << " (" << worst_w_name << "); " << unresolved << " of "
                                                    << elements << " gradient elements too small to fix the direction");
  CHECK(worst_g <= element_tol);
  // Resolved weights: the float32 rounding of w - lr in each, 2 u of |w| each, at most 4 u of the
  // tensor's largest weight.
  CHECK(worst_w <= 4 * kU);
  if (std::getenv("NCO_TRACE")) {
    std::printf("%s: full gradients %.3g, updated weights %.3g, unresolved %ld of %ld\n", case_name.c_str(), worst_g,
                worst_w, static_cast<long>(unresolved), static_cast<long>(elements));
  }
}

}  // namespace

TEST_CASE("one training step equals the official Trainer._train_one_batch", "[train][golden]") {
  if (!std::filesystem::exists(shared_golden() + "train_step/")) {
    NCO_SKIP(Missing::Data, "no official training-step goldens at " + shared_golden() + "train_step/");
  }
  for (const CaseSet& set : case_sets()) {
    for (const StepModel& sm : kModels) {
      for (const char* problem : kProblems) {
        const std::string case_dir = set.root + sm.dir + "/";
        const std::string seed = std::to_string(set.seed);
        const json g = read_json(case_dir + problem + std::string("_") + seed + ".json");
        REQUIRE(g["seed"].get<uint64_t>() == set.seed);
        // The bundled slices are a file's first 20 instances.
        const Instance batch = bundled(problem, g["num"].get<int64_t>(), g["offset"].get<int64_t>());
        const int64_t nodes = batch.size() + 1;
        const std::string case_name = std::string(sm.dir) + " " + problem + " seed " + seed;
        const auto tours = int_tensor3(g["tours"]);
        const train::TrainConfig tc = official_train_config(g);
        const auto pomo_size = g["pomo_size"].get<int64_t>();

        // Both decoder arithmetics: the official operations and the factored one training uses by
        // default (train.factored_decoding), within the same tolerances.
        for (const bool factored : {false, true}) {
          const char* label = factored ? " (factored)" : "";
          DYNAMIC_SECTION(case_name << label << ": seeded, one sampling step draws the official tours") {
            const auto m = model::load_official(shared_golden() + sm.dir + "/weights.pt", sm.backbone);
            auto optimizer = train::make_optimizer(tc, *m.model);
            at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(set.seed);
            m.model->train();
            model::RolloutOptions o;
            o.decode = model::Decode::Sample;
            o.env.pomo_size = pomo_size;
            o.gen = gen;
            o.factored = factored;
            const model::Rollout r = model::rollout(*m.model, batch, o);
            check_tours(r.actions, tours);
            const auto before = snapshot(*m.model);
            const auto stats = train::reinforce_update(*m.model, *optimizer, nullptr, tc, batch, r);
            check_step(*m.model, before, stats, r, g, tc, case_dir, case_name, nodes);
          }
          if (sm.draws_beyond_sampling) continue;
          // And with the glimpse's fused kernels (train.fast_attention) where this CPU runs them:
          // outside a step's activation scope no weights are kept, so both its forward and its
          // backward run; the same derived tolerances hold (its sums are per head and row, far
          // shorter than the gradient's).
          // And with the encoders' self-attention fused too (train.fast_encoder), where heads are
          // 16 wide; the same tolerances again (its sums are per head and row as well).
          // And with the pointer fused as well (train.fast_pointer): its sums are per row, over the
          // embedding (forward) and the nodes (backward), as the official pointer's.
          enum class Fused { None, Decoder, DecoderAndEncoder, DecoderEncoderAndPointer };
          for (const Fused fused : {Fused::None, Fused::Decoder, Fused::DecoderAndEncoder, Fused::DecoderEncoderAndPointer}) {
            const bool fast = fused != Fused::None;
            if (fast && !model::fast_attention_available()) continue;
            const char* mode = fused == Fused::None                ? ""
                               : fused == Fused::Decoder           ? " (fast attention)"
                               : fused == Fused::DecoderAndEncoder ? " (fast attention and encoder)"
                                                                   : " (fast attention, encoder and pointer)";
            DYNAMIC_SECTION(case_name << label << mode << ": teacher-forcing the official tours gives the official update") {
              const auto m = model::load_official(shared_golden() + sm.dir + "/weights.pt", sm.backbone);
              auto optimizer = train::make_optimizer(tc, *m.model);
              m.model->train();
              model::RolloutOptions o;
              o.forced_actions = tours;
              o.factored = factored;
              if (fast) o.arithmetic = model::DecoderArithmetic::Fast;
              o.fast_encoder = fused == Fused::DecoderAndEncoder || fused == Fused::DecoderEncoderAndPointer;
              o.fast_pointer = fused == Fused::DecoderEncoderAndPointer;
              const model::Rollout r = model::rollout(*m.model, batch, o);
              const auto before = snapshot(*m.model);
              const auto stats = train::reinforce_update(*m.model, *optimizer, nullptr, tc, batch, r);
              check_step(*m.model, before, stats, r, g, tc, case_dir, case_name, nodes, fast);
            }
          }
        }
      }
    }
  }
}
