// Single-task POMO (MVMoE's SINGLEModel): MTPOMO's architecture with the features and context of
// one variant (docs/PROTOCOLS.md §4.1): customers (x, y, q) or, with TW, (x, y, q, tw_start,
// tw_end); C_t = [load] + [time if TW] + [length if L] + [open if O].
#include "models/backbones/backbones.h"

#include "core/error.h"

namespace nco::model {

namespace {

std::shared_ptr<RoutingModelImpl> make_pomo(const ModelConfig& c) {
  require_protocol(c, Protocol::Mvmoe);
  if (!c.task) throw ConfigError("backbone " + c.backbone + " is single-task: set model.task (e.g. VRPTW) or one env variant");
  const Variant& v = *c.task;
  AttentionModelOptions o = pomo_family_options(c, "instance");
  o.tw_features = v.tw;
  o.context_columns = {0};  // load
  if (v.tw) o.context_columns.push_back(1);
  if (v.limit) o.context_columns.push_back(2);
  if (v.open) o.context_columns.push_back(3);
  return std::make_shared<AttentionModelImpl>(o);
}

}  // namespace

void register_pomo_backbone() {
  BackboneInfo b;
  b.name = "pomo";
  b.summary = "single-task POMO (Kwon et al. 2020) in MVMoE's layout: one variant's features and context";
  b.home = Protocol::Mvmoe;
  b.single_task = true;
  b.official = OfficialFormat::PomoFamily;
  b.build = BackboneFactory(make_pomo);
  register_backbone(std::move(b));
}

}  // namespace nco::model
