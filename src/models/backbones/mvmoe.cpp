// MVMoE/4E (Zhou et al. 2024): MTPOMO with every encoder FFN a 4-expert top-2 MoE of MLPs and
// the decoder's head combine a MoE of Linear experts. 3,682,176 parameters at d = 128, L = 6.
#include "models/backbones/backbones.h"

namespace nco::model {

namespace {

std::shared_ptr<RoutingModelImpl> make_mvmoe(const ModelConfig& c) {
  if (c.protocol == Protocol::RouteFinder) return make_routefinder_baseline(c, "moe", "moe");
  AttentionModelOptions o = pomo_family_options(c, "instance");
  o.encoder.moe_layers.assign(static_cast<std::size_t>(c.encoder_layers), true);
  o.decoder.combine = "moe";
  return std::make_shared<AttentionModelImpl>(o);
}

}  // namespace

void register_mvmoe_backbone() {
  BackboneInfo b;
  b.name = "mvmoe";
  b.summary = "MVMoE (Zhou et al. 2024): MoE encoder FFNs and head combine";
  b.home = Protocol::Mvmoe;
  b.mixture_of_experts = true;
  b.official = OfficialFormat::PomoFamily;
  b.training_coupling = BatchCoupling::BalanceSums;
  b.build = BackboneFactory(make_mvmoe);
  register_backbone(std::move(b));
}

}  // namespace nco::model
