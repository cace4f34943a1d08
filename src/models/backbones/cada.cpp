// CaDA (Li et al. 2025, folder 100/ of the official code): constraint prompt, dual-branch sparse /
// global encoder of post-norm RMSNorm + SwiGLU layers fused per layer, the POMO decoder over five
// context variables. 3,421,488 parameters at d = 128.
#include "models/backbones/backbones.h"

#include "models/cada_model.h"

namespace nco::model {

namespace {

std::shared_ptr<RoutingModelImpl> make_cada(const ModelConfig& c) {
  require_protocol(c, Protocol::RouteFinder);
  CadaOptions o;
  o.layer.embedding = c.embedding;
  o.layer.heads = c.heads;
  o.layer.layers = c.encoder_layers;
  o.layer.ff_hidden = c.ff_hidden;
  o.layer.sparse_topk = -1;  // half the tokens of the sparse branch: floor((N+1)/2)
  o.decoder.embedding = c.embedding;
  o.decoder.heads = c.heads;
  o.decoder.logit_clipping = c.logit_clipping;
  o.decoder.strategy = c.strategy;
  o.decoder.residual_before_projection = c.residual_before_projection;
  return std::make_shared<CadaModelImpl>(o);
}

}  // namespace

void register_cada_backbone() {
  BackboneInfo b;
  b.name = "cada";
  b.summary = "CaDA (Li et al. 2025): constraint prompt and a dual sparse/global encoder";
  b.home = Protocol::RouteFinder;
  b.official = OfficialFormat::Cada;
  b.build = BackboneFactory(make_cada);
  register_backbone(std::move(b));
}

}  // namespace nco::model
