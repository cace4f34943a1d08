// MTPOMO (POMO-MTL, Liu et al. 2024): MVMoE's MTLModel. Instance norm, dense FFNs, the
// decoder query from [h_last, load, time, length, open]. 1,254,656 parameters at d = 128, L = 6.
#include "models/backbones/backbones.h"

#include "models/blocks.h"

namespace nco::model {

AttentionModelOptions pomo_family_options(const ModelConfig& c, const std::string& default_norm) {
  AttentionModelOptions o;
  o.encoder.embedding = c.embedding;
  o.encoder.heads = c.heads;
  o.encoder.layers = c.encoder_layers;
  o.encoder.ff_hidden = c.ff_hidden;
  o.encoder.norm = parse_norm(c.norm.empty() ? default_norm : c.norm);
  o.encoder.experts = c.experts;
  o.encoder.topk = c.topk;
  o.decoder.embedding = c.embedding;
  o.decoder.heads = c.heads;
  o.decoder.logit_clipping = c.logit_clipping;
  o.decoder.experts = c.experts;
  o.decoder.topk = c.topk;
  o.decoder.ff_hidden = c.ff_hidden;
  o.decoder.strategy = c.strategy;
  o.decoder.residual_before_projection = c.residual_before_projection;
  return o;
}

namespace {

std::shared_ptr<RoutingModelImpl> make_mtpomo(const ModelConfig& c) {
  if (c.protocol == Protocol::RouteFinder) return make_routefinder_baseline(c, "mlp", "dense");
  return std::make_shared<AttentionModelImpl>(pomo_family_options(c, "instance"));
}

}  // namespace

void register_mtpomo_backbone() {
  BackboneInfo b;
  b.name = "mtpomo";
  b.summary = "POMO-MTL (Liu et al. 2024): the multi-task POMO";
  b.home = Protocol::Mvmoe;
  b.default_choice = true;
  b.official = OfficialFormat::PomoFamily;
  b.build = BackboneFactory(make_mtpomo);
  register_backbone(std::move(b));
}

}  // namespace nco::model
