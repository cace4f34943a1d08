// Internal: what the backbone files share, and their registration functions.
#pragma once

#include "models/attention_model.h"
#include "models/model.h"

namespace nco::model {

/// Options shared by the POMO family: dims from the config, post-norm encoder, dense decoder.
AttentionModelOptions pomo_family_options(const ModelConfig& c, const std::string& default_norm);

/// Each backbone file registers its backbone (catalog.h); models/builtins/builtins.cpp calls each once.
void register_pomo_backbone();
void register_mtpomo_backbone();
void register_mvmoe_backbone();
void register_mvmoe_light_backbone();
void register_reld_backbone();
void register_routefinder_backbone();
void register_cada_backbone();

/// RouteFinder's own MTPOMO / MVMoE / MVMoE-L (docs/PROTOCOLS.md §4.2): RL4CO encoder
/// with post-norm instance norm and an MLP (`ffn` "mlp") or MoE FFN, RL4CO decoder with
/// `combine` dense / moe / light, the baselines' features and 4-wide context.
std::shared_ptr<RoutingModelImpl> make_routefinder_baseline(const ModelConfig& c, const std::string& ffn,
                                                            const std::string& combine);

/// Throws ConfigError if `c` asks for `backbone` on a protocol it is not defined for.
void require_protocol(const ModelConfig& c, Protocol protocol);

}  // namespace nco::model
