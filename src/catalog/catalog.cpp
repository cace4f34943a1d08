#include "catalog/catalog.h"

#include <stdexcept>

namespace nco::model {

namespace {

const char* const kHowToRegister = "call nco::model::register_builtins() (models/builtins/builtins.h) before using the catalog";

struct MaskEntry {
  AttentionMask mask;
  const char* name;
};

// Masks are a closed set: the decoder implements each one.
const MaskEntry kMasks[] = {
    {AttentionMask::Feasible, "feasible"},
    {AttentionMask::Unvisited, "unvisited"},
    {AttentionMask::FeasibleBias, "feasible_bias"},
};

}  // namespace

AttentionMask parse_attention_mask(const std::string& name) {
  for (const auto& m : kMasks) {
    if (name == m.name) return m.mask;
  }
  const auto names = attention_mask_names();
  throw ConfigError("unknown attention mask '" + name + "': expected one of " + join(names, ", ") + did_you_mean(name, names));
}

std::string attention_mask_name(AttentionMask mask) {
  for (const auto& m : kMasks) {
    if (m.mask == mask) return m.name;
  }
  throw std::logic_error("attention mask without a name");
}

std::vector<std::string> attention_mask_names() {
  std::vector<std::string> out;
  for (const auto& m : kMasks) out.push_back(m.name);
  return out;
}

NamedRegistry<BackboneInfo>& backbone_registry() {
  static NamedRegistry<BackboneInfo> registry("backbone", kHowToRegister);
  return registry;
}

NamedRegistry<ContextInfo>& context_registry() {
  static NamedRegistry<ContextInfo> registry("context module", kHowToRegister);
  return registry;
}

NamedRegistry<StrategyPreset>& strategy_registry() {
  static NamedRegistry<StrategyPreset> registry("query strategy", kHowToRegister);
  return registry;
}

void register_backbone(BackboneInfo info) {
  if (info.default_choice && !backbone_registry().empty()) {
    for (const auto& b : backbone_registry().entries()) {
      if (b.default_choice) throw std::logic_error("backbones " + b.name + " and " + info.name + " are both the default");
    }
  }
  backbone_registry().add(std::move(info));
}

void register_context_module(ContextInfo info) { context_registry().add(std::move(info)); }

void register_strategy(StrategyPreset preset) {
  if (!context_registry().find(preset.context)) {
    throw std::logic_error("strategy " + preset.name + " names context module '" + preset.context + "', which is not registered");
  }
  if (preset.original && !strategy_registry().empty()) {
    for (const auto& p : strategy_registry().entries()) {
      if (p.original) throw std::logic_error("strategies " + p.name + " and " + preset.name + " are both the original one");
    }
  }
  strategy_registry().add(std::move(preset));
}

const BackboneInfo& backbone_info(const std::string& name) { return backbone_registry().at(name); }

std::vector<std::string> backbone_names() { return backbone_registry().names(); }

std::vector<std::string> official_backbone_names() {
  std::vector<std::string> out;
  for (const auto& b : backbone_registry().entries()) {
    if (b.official != OfficialFormat::None) out.push_back(b.name);
  }
  return out;
}

const BackboneInfo& default_backbone() {
  for (const auto& b : backbone_registry().entries()) {
    if (b.default_choice) return b;
  }
  throw std::logic_error("no backbone is registered as the default");
}

const BackboneInfo* official_backbone_with(OfficialFormat format, bool mixture_of_experts, bool decoder_gate,
                                           bool decoder_ffn) {
  for (const auto& b : backbone_registry().entries()) {
    if (b.official == format && !b.single_task && b.mixture_of_experts == mixture_of_experts &&
        b.official_decoder_gate == decoder_gate && b.official_decoder_ffn == decoder_ffn) {
      return &b;
    }
  }
  return nullptr;
}

std::vector<std::string> compared_strategy_names() {
  std::vector<std::string> out;
  for (const auto& p : strategy_registry().entries()) {
    if (!p.ablation) out.push_back(p.name);
  }
  return out;
}

std::vector<std::string> context_module_names() { return context_registry().names(); }

const ContextInfo& context_info(const std::string& name) { return context_registry().at(name); }

std::vector<std::string> QueryStrategy::preset_names() { return strategy_registry().names(); }

QueryStrategy QueryStrategy::preset(const std::string& name) {
  const StrategyPreset& p = strategy_registry().at(to_lower(name));
  return {p.mask, p.context};
}

QueryStrategy QueryStrategy::original() {
  for (const auto& p : strategy_registry().entries()) {
    if (p.original) return {p.mask, p.context};
  }
  throw std::logic_error("no query strategy is registered as the original one");
}

std::string QueryStrategy::name() const {
  for (const auto& p : strategy_registry().entries()) {
    if (p.mask == mask && context == p.context) return p.name;
  }
  return attention_mask_name(mask) + "+" + context;
}

}  // namespace nco::model
