#include "search/sgbs_eas.h"

#include <torch/types.h>

#include "core/error.h"

namespace nco::search {

SgbsEasOptions published_sgbs_eas_options() {
  SgbsEasOptions o;
  o.eas.parameters = EasParameters::Layer;
  o.eas.imitation_weight = 0.01;
  o.eas.weight_decay = 0.0;
  return o;
}

SearchOutcome sgbs_eas(model::RoutingModelImpl& model, const Instance& instance, const SgbsEasOptions& options,
                       const model::RolloutOptions& rollout) {
  if (options.eas.parameters != EasParameters::Layer) throw ConfigError("sgbs-eas: adapts EAS-Lay's layer, not the embeddings");
  check_sgbs_options(model, options.sgbs);
  EasRun run(model, instance, options.eas, rollout);
  SearchOutcome& out = run.outcome();
  while (!run.spent()) {
    run.iterate();
    torch::NoGradGuard no_grad;
    beam_search(model, run.started(), run.pomo_reward(), options.sgbs, run.best(), out);
  }
  SearchOutcome result = out;
  result.cost = run.best().cost();
  result.actions = run.best().actions();
  return result;
}

}  // namespace nco::search
