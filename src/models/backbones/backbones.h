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

}  // namespace nco::model
