#include "search/pomo_start.h"

#include <torch/types.h>

#include <string>

#include "core/error.h"
#include "models/row_argmax.h"

namespace nco::search {

void greedy_to_end(model::RoutingModelImpl& model, Env& env, int64_t& calls) {
  const int64_t limit = 2 * env.nodes() + 2;
  while (!env.done()) {
    if (env.steps() > limit) throw Error("search: a greedy rollout did not finish within " + std::to_string(limit) + " steps");
    env.step(model::row_argmax(model.next_probs(env)));
    ++calls;
  }
}

PomoStart greedy_pomo(model::RoutingModelImpl& model, const Instance& instance, const EnvOptions& options, int64_t& calls) {
  EnvOptions env_options = options;
  env_options.multi_start = true;
  Env pomo(instance, env_options);
  pomo.step(pomo.start_nodes());
  const int64_t b = pomo.batch(), p = pomo.pomo();
  Env started = pomo.gather_trajectories(torch::arange(p, torch::kLong).unsqueeze(0).expand({b, p}));
  greedy_to_end(model, pomo, calls);
  return {std::move(started), std::move(pomo)};
}

}  // namespace nco::search
