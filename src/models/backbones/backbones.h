// Internal: one factory per backbone file; the registry in model.cpp lists them.
#pragma once

#include "models/attention_model.h"
#include "models/model.h"

namespace nco::model {

/// Options shared by the POMO family: dims from the config, post-norm encoder, dense decoder.
AttentionModelOptions pomo_family_options(const ModelConfig& c, const std::string& default_norm);

std::shared_ptr<RoutingModelImpl> make_pomo(const ModelConfig& c);
std::shared_ptr<RoutingModelImpl> make_mtpomo(const ModelConfig& c);
std::shared_ptr<RoutingModelImpl> make_mvmoe(const ModelConfig& c);
std::shared_ptr<RoutingModelImpl> make_mvmoe_light(const ModelConfig& c);
std::shared_ptr<RoutingModelImpl> make_reld(const ModelConfig& c);
std::shared_ptr<RoutingModelImpl> make_routefinder(const ModelConfig& c);
std::shared_ptr<RoutingModelImpl> make_cada(const ModelConfig& c);

/// RouteFinder's own MTPOMO / MVMoE / MVMoE-L (docs/PROTOCOLS.md §4.2): RL4CO encoder
/// with post-norm instance norm and an MLP (`ffn` "mlp") or MoE FFN, RL4CO decoder with
/// `combine` dense / moe / light, the baselines' features and 4-wide context.
std::shared_ptr<RoutingModelImpl> make_routefinder_baseline(const ModelConfig& c, const std::string& ffn,
                                                            const std::string& combine);

/// Throws ConfigError if `c` asks for `backbone` on a protocol it is not defined for.
void require_protocol(const ModelConfig& c, Protocol protocol);

}  // namespace nco::model
