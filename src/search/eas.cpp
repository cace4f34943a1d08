#include "search/eas.h"

#include <torch/types.h>
#include <torch/optim/adam.h>

#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

#include "core/error.h"
#include "models/decoder.h"
#include "search/pomo_start.h"
#include "search/row_draws.h"

namespace nco::search {

// Named, not anonymous: EasRun::State (external linkage) holds one.
namespace eas_detail {

// Every parameter of the model untrainable while it lives, each flag restored after: the
// search's gradients then reach its own parameters alone, and no step records the model's.
class FrozenParameters {
 public:
  explicit FrozenParameters(torch::nn::Module& module) {
    for (auto& p : module.parameters()) {
      flags_.emplace_back(p, p.requires_grad());
      p.requires_grad_(false);
    }
  }
  ~FrozenParameters() {
    for (auto& [p, flag] : flags_) p.requires_grad_(flag);
  }
  FrozenParameters(const FrozenParameters&) = delete;
  FrozenParameters& operator=(const FrozenParameters&) = delete;

 private:
  std::vector<std::pair<at::Tensor, bool>> flags_;
};

}  // namespace eas_detail

namespace {

std::vector<uint64_t> seeds_or_default(const std::vector<uint64_t>& seeds, int64_t rows) {
  if (seeds.empty()) {
    std::vector<uint64_t> out(static_cast<std::size_t>(rows));
    for (int64_t r = 0; r < rows; ++r) out[static_cast<std::size_t>(r)] = row_seed(0, r, 0);
    return out;
  }
  if (static_cast<int64_t>(seeds.size()) != rows) {
    throw Error("eas: " + std::to_string(seeds.size()) + " row seeds for a batch of " + std::to_string(rows) + " rows");
  }
  return seeds;
}

// The trajectory of `started` whose POMO start is each row's incumbent's first customer: every
// tour a search keeps begins at one of the starts, so the replay can set off from that state.
at::Tensor replay_start(const Env& started, const at::Tensor& incumbent) {
  const auto first = incumbent.select(1, 1).unsqueeze(1);  // [B, 1]
  const auto match = started.start_nodes() == first;
  if (!match.any(1).all().item<bool>()) throw Error("eas: an incumbent tour begins at no POMO start of its row");
  return match.to(torch::kLong).argmax(1, /*keepdim=*/true);
}

}  // namespace

void check_eas_options(const model::RoutingModelImpl& model, const EasOptions& options) {
  if (options.iterations < 0) throw ConfigError("eas: the iterations must be 0 or more (got " + std::to_string(options.iterations) + ")");
  if (!(options.seconds >= 0)) throw ConfigError("eas: the time budget must be 0 (none) or positive");
  if (!(options.learning_rate > 0)) throw ConfigError("eas: the learning rate must be positive");
  if (!(options.imitation_weight >= 0)) throw ConfigError("eas: lambda, the imitation weight, must be 0 or more");
  if (!model::eval_chunks_independent(model.config())) {
    throw ConfigError("eas: backbone " + model.config().backbone + " decodes a batch as a whole; EAS trains parameters "
                      "per row and needs rows that decode on their own");
  }
}

struct EasRun::State {
  model::RoutingModelImpl& model;
  EasOptions options;
  eas_detail::FrozenParameters frozen;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  SearchOutcome out;
  std::optional<BestTours> best;
  std::optional<Env> started;
  std::optional<RowDraws> draws;
  at::Tensor pomo_reward;
  std::vector<at::Tensor> parameters;
  std::optional<torch::optim::Adam> optimizer;

  State(model::RoutingModelImpl& m, const EasOptions& o) : model(m), options(o), frozen(m) {}

  void add_parameters(int64_t rows);
};

// EAS-Lay: W1, b1 uniform in +-1/sqrt(d) (a linear layer's default), drawn from each row's own
// stream; W2 = b2 = 0, so the added layer starts as the identity, bit for bit.
// EAS-Emb: a trainable copy of the pointer keys.
void EasRun::State::add_parameters(int64_t rows) {
  model::DecoderImpl& decoder = model.light_decoder();
  if (options.parameters == EasParameters::Embeddings) {
    auto keys = decoder.pointer_keys().detach().clone().requires_grad_(true);
    parameters = {keys};
    decoder.adapt(nullptr, keys);
    return;
  }
  const int64_t d = decoder.options().embedding;
  const double bound = 1.0 / std::sqrt(static_cast<double>(d));
  auto w1 = ((draws->uniforms({d, d}) * 2 - 1) * bound).requires_grad_(true);
  auto b1 = ((draws->uniforms({1, d}) * 2 - 1) * bound).requires_grad_(true);
  auto w2 = torch::zeros({rows, d, d}).requires_grad_(true);
  auto b2 = torch::zeros({rows, 1, d}).requires_grad_(true);
  parameters = {w1, b1, w2, b2};
  decoder.adapt([w1, b1, w2, b2](const at::Tensor& s) { return s + (torch::matmul(torch::relu(torch::matmul(s, w1) + b1), w2) + b2); },
                at::Tensor());
}

EasRun::EasRun(model::RoutingModelImpl& model, const Instance& instance, const EasOptions& options,
               const model::RolloutOptions& rollout)
    : state_(std::make_unique<State>(model, options)) {
  check_eas_options(model, options);
  if (c10::InferenceMode::is_enabled()) throw Error("eas: trains parameters, so it cannot run under torch::InferenceMode");
  State& s = *state_;
  model::DecoderImpl& decoder = model.light_decoder();
  {
    torch::NoGradGuard no_grad;
    decoder.set_factored(rollout.factored);
    model.set_arithmetic(rollout.arithmetic);
    model.begin(instance, rollout.gen);
    PomoStart pomo = greedy_pomo(model, instance, rollout.env, s.out.decoder_calls);
    s.best.emplace(pomo.greedy.batch(), 2 * pomo.greedy.nodes() + 4);
    const auto cost = pomo.greedy.cost();
    s.best->offer(cost, pomo.greedy.actions());
    s.out.greedy_cost = std::get<0>(cost.min(1));
    s.pomo_reward = pomo.greedy.reward();
    s.started.emplace(std::move(pomo.started));
  }
  const int64_t rows = s.started->batch();
  s.draws.emplace(seeds_or_default(options.row_seeds, rows));
  s.add_parameters(rows);
  s.optimizer.emplace(s.parameters, torch::optim::AdamOptions(options.learning_rate).weight_decay(options.weight_decay));
}

EasRun::~EasRun() { state_->model.light_decoder().clear_adaptation(); }

void EasRun::iterate() {
  State& s = *state_;
  const Env& started = *s.started;
  const int64_t b = started.batch(), p = started.pomo();
  const at::Tensor incumbent = s.best->actions();
  const int64_t length = incumbent.size(1);
  const auto trajectories = torch::cat({torch::arange(p, torch::kLong).unsqueeze(0).expand({b, p}), replay_start(started, incumbent)}, 1);
  Env env = started.gather_trajectories(trajectories);
  const int64_t limit = 2 * env.nodes() + 2;
  const auto u = s.draws->uniforms({p, limit + 1});  // [B, P, steps]
  auto log_prob = torch::zeros({b, p + 1});
  for (int64_t k = 0; !env.done(); ++k) {
    if (env.steps() > limit) throw Error("eas: a rollout did not finish within " + std::to_string(limit) + " steps");
    const auto probs = s.model.next_probs(env);
    ++s.out.decoder_calls;
    const auto sampled = draw_by_inversion(probs.detach().slice(1, 0, p), u.select(2, k));
    const int64_t t = env.steps();
    const auto replayed = t < length ? incumbent.select(1, t).unsqueeze(1) : torch::zeros({b, 1}, torch::kLong);
    const auto action = torch::cat({sampled, replayed}, 1);
    log_prob = log_prob + probs.gather(2, action.unsqueeze(2)).squeeze(2).log();
    env.step(action);
  }
  s.best->offer(env.cost(), env.actions());
  if (torch::isinf(log_prob.select(1, p)).any().item<bool>()) {
    throw Error("eas: the incumbent's replay met a node of probability 0 (its tour is not feasible in its own row)");
  }
  // REINFORCE with the POMO shared baseline over the sampled tours, plus lambda times the
  // imitation of the incumbent; summed over rows, so that each row's parameters see their own
  // row's loss alone, whatever else shares the batch.
  const auto reward = env.reward().slice(1, 0, p);
  s.pomo_reward = reward;
  const auto advantage = reward - reward.mean(1, /*keepdim=*/true);
  const auto reinforce = (-advantage * log_prob.slice(1, 0, p)).mean(1);
  const auto imitation = -log_prob.select(1, p);
  const auto loss = (reinforce + s.options.imitation_weight * imitation).sum();
  s.optimizer->zero_grad();
  loss.backward();
  s.optimizer->step();
  ++s.out.iterations;
}

bool EasRun::spent() const {
  const State& s = *state_;
  if (s.out.iterations >= s.options.iterations) return true;
  if (s.options.seconds <= 0) return false;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - s.start).count() >= s.options.seconds;
}

BestTours& EasRun::best() { return *state_->best; }
const Env& EasRun::started() const { return *state_->started; }
const at::Tensor& EasRun::pomo_reward() const { return state_->pomo_reward; }
SearchOutcome& EasRun::outcome() { return state_->out; }

SearchOutcome eas(model::RoutingModelImpl& model, const Instance& instance, const EasOptions& options,
                  const model::RolloutOptions& rollout) {
  EasRun run(model, instance, options, rollout);
  while (!run.spent()) run.iterate();
  SearchOutcome out = run.outcome();
  out.cost = run.best().cost();
  out.actions = run.best().actions();
  return out;
}

}  // namespace nco::search
