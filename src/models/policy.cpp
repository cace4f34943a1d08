#include "models/policy.h"

#include <torch/torch.h>

#include "core/error.h"

namespace nco::model {

namespace {

// The official sampler: draw from every row; if any drawn probability is exactly 0 (an old CUDA
// multinomial bug), draw the whole batch again.
at::Tensor sample(const at::Tensor& probs, c10::optional<at::Generator> gen) {
  const int64_t b = probs.size(0), p = probs.size(1);
  const auto flat = probs.reshape({b * p, -1});
  for (int attempt = 0; attempt < 100; ++attempt) {
    const auto choice = torch::multinomial(flat, 1, false, gen).view({b, p});
    if (!(probs.gather(2, choice.unsqueeze(2)) == 0).any().item<bool>()) return choice;
  }
  throw Error("sampling kept drawing zero-probability nodes");
}

}  // namespace

Rollout rollout(RoutingModelImpl& model, const Instance& instance, const RolloutOptions& options) {
  const bool forcing = options.forced_actions.defined();
  EnvOptions env_options = options.env;
  if (forcing) {
    env_options.multi_start = false;
    env_options.pomo_size = options.forced_actions.size(1);
  }
  Env env(instance, env_options);
  model.begin(instance, options.gen);
  const int64_t b = env.batch(), p = env.pomo();

  std::vector<at::Tensor> probs_of_chosen{torch::ones({b, p})};  // the initial depot
  // The forced first customer: a POMO start (or the replayed one), probability 1.
  env.step(forcing ? options.forced_actions.select(2, 1).contiguous() : env.start_nodes());
  probs_of_chosen.push_back(torch::ones({b, p}));

  const int64_t limit = 2 * env.nodes() + 2;
  at::Tensor min_gap;
  while (!env.done()) {
    if (env.steps() > limit) throw Error("rollout did not finish within " + std::to_string(limit) + " steps");
    const auto probs = model.next_probs(env);
    at::Tensor action;
    if (forcing) {
      const int64_t t = env.steps();
      action = t < options.forced_actions.size(2) ? options.forced_actions.select(2, t).contiguous()
                                                  : torch::zeros({b, p}, torch::kLong);
    } else if (options.decode == Decode::Greedy) {
      action = probs.argmax(2);
      if (options.track_near_ties) {
        const auto top2 = std::get<0>(probs.detach().topk(2, 2));
        const auto gap = top2.select(2, 0) - top2.select(2, 1);
        min_gap = min_gap.defined() ? torch::minimum(min_gap, gap) : gap;
      }
    } else {
      action = sample(probs.detach(), options.gen);
    }
    if (options.observe) options.observe(env, probs, action);
    probs_of_chosen.push_back(probs.gather(2, action.unsqueeze(2)).squeeze(2));
    env.step(action);
  }
  Rollout r;
  r.actions = env.actions();
  r.chosen_prob = torch::stack(probs_of_chosen, 2);
  r.log_prob = r.chosen_prob.log().sum(2);
  r.cost = env.cost();
  r.aux_loss = model.aux_loss();
  r.steps = env.steps();
  if (options.track_near_ties && !forcing && options.decode == Decode::Greedy) {
    r.min_top2_gap = min_gap.defined() ? min_gap : torch::ones({b, p});
  }
  return r;
}

}  // namespace nco::model
