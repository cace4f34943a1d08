#include "models/policy.h"

#include <torch/types.h>

#include "core/error.h"
#include "models/decoder.h"
#include "models/row_argmax.h"
#include "models/row_sampler.h"

namespace nco::model {

namespace {

// The official sampler: torch's multinomial draw from every row (row_sampler.h: its draws, in
// one pass); if any drawn probability is exactly 0 (an old CUDA multinomial bug), draw the whole
// batch again.
at::Tensor sample(const at::Tensor& probs, c10::optional<at::Generator> gen) {
  const int64_t b = probs.size(0), p = probs.size(1);
  const auto flat = probs.reshape({b * p, -1});
  for (int attempt = 0; attempt < 100; ++attempt) {
    const auto draw = sample_rows(flat, gen);
    if (!draw.drew_zero) return draw.index.view({b, p});
  }
  throw Error("sampling kept drawing zero-probability nodes");
}

}  // namespace

struct RolloutRun::State {
  RoutingModelImpl& model;
  RolloutOptions options;
  Env env;
  bool forcing;
  int64_t limit;
  std::vector<at::Tensor> probs_of_chosen;
  at::Tensor min_gap;

  State(RoutingModelImpl& m, const Instance& instance, const RolloutOptions& o, const EnvOptions& env_options)
      : model(m), options(o), env(instance, env_options), forcing(o.forced_actions.defined()), limit(2 * env.nodes() + 2) {}
};

namespace {

EnvOptions env_options_of(const RolloutOptions& options) {
  EnvOptions env_options = options.env;
  if (options.forced_actions.defined()) {
    env_options.multi_start = false;
    env_options.pomo_size = options.forced_actions.size(1);
  }
  return env_options;
}

}  // namespace

RolloutRun::RolloutRun(RoutingModelImpl& model, const Instance& instance, const RolloutOptions& options)
    : state_(std::make_unique<State>(model, instance, options, env_options_of(options))) {
  State& s = *state_;
  model.light_decoder().set_factored(options.factored);
  model.set_arithmetic(options.arithmetic, options.fast_encoder, options.fast_pointer);
  model.begin(instance, options.gen);
  const int64_t b = s.env.batch(), p = s.env.pomo();
  s.probs_of_chosen.push_back(torch::ones({b, p}));  // the initial depot
  // The forced first customer: a POMO start (or the replayed one), probability 1.
  s.env.step(s.forcing ? options.forced_actions.select(2, 1).contiguous() : s.env.start_nodes());
  s.probs_of_chosen.push_back(torch::ones({b, p}));
}

RolloutRun::RolloutRun(RolloutRun&&) noexcept = default;
RolloutRun& RolloutRun::operator=(RolloutRun&&) noexcept = default;
RolloutRun::~RolloutRun() = default;

bool RolloutRun::done() const { return state_->env.done(); }
int64_t RolloutRun::steps() const { return state_->env.steps(); }

void RolloutRun::step() {
  State& s = *state_;
  Env& env = s.env;
  const RolloutOptions& options = s.options;
  if (!env.done() && env.steps() > s.limit) throw Error("rollout did not finish within " + std::to_string(s.limit) + " steps");
  const int64_t b = env.batch(), p = env.pomo();
  const auto probs = s.model.next_probs(env);
  at::Tensor action;
  if (s.forcing) {
    const int64_t t = env.steps();
    action = t < options.forced_actions.size(2) ? options.forced_actions.select(2, t).contiguous()
                                                : torch::zeros({b, p}, torch::kLong);
  } else if (options.decode == Decode::Greedy) {
    action = row_argmax(probs);
    if (options.track_near_ties) {
      const auto top2 = std::get<0>(probs.detach().topk(2, 2));
      const auto gap = top2.select(2, 0) - top2.select(2, 1);
      s.min_gap = s.min_gap.defined() ? torch::minimum(s.min_gap, gap) : gap;
    }
  } else {
    auto draw_from = probs.detach();
    // softmax(log p / T) rather than p^(1/T) renormalised: the same distribution, without the
    // underflow of every entry that small temperatures would bring.
    if (options.temperature != 1.0) draw_from = torch::softmax(draw_from.log() / options.temperature, 2);
    action = sample(draw_from, options.gen);
  }
  if (options.observe) options.observe(env, probs, action);
  s.probs_of_chosen.push_back(probs.gather(2, action.unsqueeze(2)).squeeze(2));
  env.step(action);
}

Rollout RolloutRun::finish() {
  State& s = *state_;
  Rollout r;
  r.actions = s.env.actions();
  r.chosen_prob = torch::stack(s.probs_of_chosen, 2);
  r.log_prob = r.chosen_prob.log().sum(2);
  r.cost = s.env.cost();
  r.aux_loss = s.model.aux_loss();
  r.steps = s.env.steps();
  if (s.options.track_near_ties && !s.forcing && s.options.decode == Decode::Greedy) {
    r.min_top2_gap = s.min_gap.defined() ? s.min_gap : torch::ones({s.env.batch(), s.env.pomo()});
  }
  return r;
}

Rollout rollout(RoutingModelImpl& model, const Instance& instance, const RolloutOptions& options) {
  RolloutRun run(model, instance, options);
  while (!run.done()) run.step();
  return run.finish();
}

}  // namespace nco::model
