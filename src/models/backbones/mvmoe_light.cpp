// MVMoE/4E-L: MVMoE's encoder and a hierarchically gated decoder that picks, per step, the dense
// or the MoE head combine (docs/PROTOCOLS.md §5.4). 3,698,944 parameters at d = 128, L = 6.
#include "models/backbones/backbones.h"

namespace nco::model {

namespace {

std::shared_ptr<RoutingModelImpl> make_mvmoe_light(const ModelConfig& c) {
  if (c.protocol == Protocol::RouteFinder) return make_routefinder_baseline(c, "moe", "light");
  AttentionModelOptions o = pomo_family_options(c, "instance");
  o.encoder.moe_layers.assign(static_cast<std::size_t>(c.encoder_layers), true);
  o.decoder.combine = "light";
  return std::make_shared<AttentionModelImpl>(o);
}

}  // namespace

void register_mvmoe_light_backbone() {
  BackboneInfo b;
  b.name = "mvmoe_light";
  b.summary = "MVMoE-L: MVMoE with a gated dense/MoE decoder combine";
  b.home = Protocol::Mvmoe;
  b.mixture_of_experts = true;
  b.official = OfficialFormat::PomoFamily;
  b.official_decoder_gate = true;
  b.training_coupling = BatchCoupling::SharedGate;
  b.couples_eval_batch = true;
  b.build = BackboneFactory(make_mvmoe_light);
  register_backbone(std::move(b));
}

}  // namespace nco::model
