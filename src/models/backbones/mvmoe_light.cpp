// MVMoE/4E-L: MVMoE's encoder and a hierarchically gated decoder that picks, per step, the dense
// or the MoE head combine (docs/PROTOCOLS.md §5.4). 3,698,944 parameters at d = 128, L = 6.
#include "models/backbones/backbones.h"

namespace nco::model {

std::shared_ptr<RoutingModelImpl> make_mvmoe_light(const ModelConfig& c) {
  if (c.protocol == Protocol::RouteFinder) return make_routefinder_baseline(c, "moe", "light");
  AttentionModelOptions o = pomo_family_options(c, "instance");
  o.encoder.moe_layers.assign(static_cast<std::size_t>(c.encoder_layers), true);
  o.decoder.combine = "light";
  return std::make_shared<AttentionModelImpl>(o);
}

}  // namespace nco::model
