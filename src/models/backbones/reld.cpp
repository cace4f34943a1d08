// ReLD-MTL (Huang et al. 2025): MTPOMO without normalisation, and after the decoder's attention
// the identity mapping h_last + W_idt C_t plus a residual feed-forward (docs/PROTOCOLS.md §5.5).
// 1,383,808 parameters at d = 128, L = 6. With CARM, h_M joins the sum before the feed-forward;
// model.idt = false drops the identity mapping (the paper's "CARM w/o IDT").
#include "models/backbones/backbones.h"

namespace nco::model {

namespace {

std::shared_ptr<RoutingModelImpl> make_reld(const ModelConfig& c) {
  require_protocol(c, Protocol::Mvmoe);
  AttentionModelOptions o = pomo_family_options(c, "none");
  o.decoder.idt = c.idt;
  o.decoder.feed_forward = true;
  return std::make_shared<AttentionModelImpl>(o);
}

}  // namespace

void register_reld_backbone() {
  BackboneInfo b;
  b.name = "reld";
  b.summary = "ReLD (Huang et al. 2025): no norm, identity mapping and a decoder feed-forward";
  b.home = Protocol::Mvmoe;
  b.official = OfficialFormat::PomoFamily;
  b.official_decoder_ffn = true;
  b.build = BackboneFactory(make_reld);
  register_backbone(std::move(b));
}

}  // namespace nco::model
