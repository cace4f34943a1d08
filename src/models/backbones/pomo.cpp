// Single-task POMO (MVMoE's SINGLEModel): MTPOMO's architecture with the features and context of
// one variant (docs/PROTOCOLS.md §4.1): customers (x, y, q) or, with TW, (x, y, q, tw_start,
// tw_end); C_t = [load] + [time if TW] + [length if L] + [open if O].
#include "models/backbones/backbones.h"

#include "core/error.h"

namespace nco::model {

std::shared_ptr<RoutingModelImpl> make_pomo(const ModelConfig& c) {
  require_protocol(c, Protocol::Mvmoe);
  if (!c.task) throw ConfigError("backbone pomo is single-task: set model.task (e.g. VRPTW) or one env variant");
  const Variant& v = *c.task;
  AttentionModelOptions o = pomo_family_options(c, "instance");
  o.tw_features = v.tw;
  o.context_columns = {0};  // load
  if (v.tw) o.context_columns.push_back(1);
  if (v.limit) o.context_columns.push_back(2);
  if (v.open) o.context_columns.push_back(3);
  return std::make_shared<AttentionModelImpl>(o);
}

}  // namespace nco::model
