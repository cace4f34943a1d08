// RF-TE, RouteFinder's transformer (Berto et al. 2025): its init embedding of 5 global and 7
// customer features, 6 pre-norm RMSNorm + SwiGLU blocks with a final norm, the RL4CO pointer
// decoder over C_t = [available_load, time, remaining_distance]. 1,677,824 parameters at d = 128
// (16,384 of them RL4CO's unused project_fixed_context). Also RouteFinder's MTPOMO/MVMoE baselines.
#include "models/backbones/backbones.h"

#include "core/error.h"
#include "models/routefinder_model.h"

namespace nco::model {

namespace {

RouteFinderModelOptions rl4co_options(const ModelConfig& c) {
  RouteFinderModelOptions o;
  o.encoder.embedding = c.embedding;
  o.encoder.heads = c.heads;
  o.encoder.layers = c.encoder_layers;
  o.encoder.ff_hidden = c.ff_hidden;
  o.encoder.experts = c.experts;
  o.encoder.topk = c.topk;
  o.decoder.embedding = c.embedding;
  o.decoder.heads = c.heads;
  o.decoder.logit_clipping = c.logit_clipping;
  o.decoder.experts = c.experts;
  o.decoder.topk = c.topk;
  o.decoder.strategy = c.strategy;
  o.decoder.residual_before_projection = c.residual_before_projection;
  return o;
}

}  // namespace

void require_protocol(const ModelConfig& c, Protocol protocol) {
  if (c.protocol != protocol) {
    throw ConfigError("backbone " + c.backbone + " is defined on the " + protocol_name(protocol) +
                      " protocol only (env.protocol=" + protocol_name(protocol) + ")");
  }
}

namespace {

std::shared_ptr<RoutingModelImpl> make_routefinder(const ModelConfig& c) {
  require_protocol(c, Protocol::RouteFinder);
  RouteFinderModelOptions o = rl4co_options(c);
  o.encoder.norm = parse_norm(c.norm.empty() ? "rms" : c.norm);
  o.encoder.prenorm = true;
  o.encoder.final_norm = true;
  o.encoder.ffn = "swiglu";
  o.rf_features = true;
  return std::make_shared<RouteFinderModelImpl>(o);
}

}  // namespace

void register_routefinder_backbone() {
  BackboneInfo b;
  b.name = "routefinder";
  b.summary = "RF-TE, RouteFinder's transformer (Berto et al. 2025)";
  b.home = Protocol::RouteFinder;
  b.official = OfficialFormat::RouteFinder;
  b.build = BackboneFactory(make_routefinder);
  register_backbone(std::move(b));
}

std::shared_ptr<RoutingModelImpl> make_routefinder_baseline(const ModelConfig& c, const std::string& ffn,
                                                            const std::string& combine) {
  RouteFinderModelOptions o = rl4co_options(c);
  o.encoder.norm = parse_norm(c.norm.empty() ? "instance" : c.norm);
  o.encoder.prenorm = false;
  o.encoder.final_norm = false;
  o.encoder.ffn = ffn;
  o.decoder.combine = combine;
  o.rf_features = false;
  return std::make_shared<RouteFinderModelImpl>(o);
}

}  // namespace nco::model
