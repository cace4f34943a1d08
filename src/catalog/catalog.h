// The catalog of what a model can be made of: backbones, context modules and the query-strategy
// presets built from them, one registry per axis. Torch-free, so configs are checked, help is
// written and sweeps are planned without building a model.
//
// Every entry is registered by the one file that implements it, through one line of the built-in
// list (models/builtins/builtins.cpp); the registries hold the models layer's factories
// type-erased (std::any), so this layer needs nothing of torch. A test registers a dummy of each
// kind and finds it in help, validation and a training step.
#pragma once

#include <any>
#include <string>
#include <vector>

#include "core/registry.h"
#include "problem/variant.h"

namespace nco::model {

/// The decoder attention mask of a query strategy: `feasible` (PRE) hides visited and currently
/// infeasible nodes, `unvisited` (FGE) only visited ones. `feasible_bias` is what CaDA's official
/// code does, neither PRE nor FGE: it adds the boolean feasibility mask to the scores (+1 on
/// feasible nodes, nothing hidden); kept so CaDA's published numbers can be reproduced.
enum class AttentionMask { Feasible, Unvisited, FeasibleBias };

AttentionMask parse_attention_mask(const std::string& name);
std::string attention_mask_name(AttentionMask mask);
std::vector<std::string> attention_mask_names();

/// The layout of a backbone's official checkpoints (what nco-import / nco-eval --from official
/// read and nco-import --to official writes).
enum class OfficialFormat {
  None,         ///< no official checkpoints are read
  PomoFamily,   ///< Routing-MVMoE / ReLD: {'model_state_dict': OrderedDict} or a plain dict
  RouteFinder,  ///< RL4CO: a plain policy state dict, or a Lightning checkpoint ('state_dict' with 'policy.' keys)
  Cada,         ///< CaDA's {'model_state_dict': ...} or a plain dict of VRPModel
};

/// How the instances of a training batch interact in a backbone's loss.
enum class BatchCoupling {
  None,         ///< the loss decomposes over instances
  BalanceSums,  ///< only through MoE load-balancing losses: per-expert sums over the batch (MVMoE)
  SharedGate,   ///< those, and a gate from the batch's mean with one branch drawn per call (MVMoE-L)
};

/// One backbone: what config validation, help, checkpoint import, the trainer's sharding and the
/// benchmarks need to know of it, and its factory.
struct BackboneInfo {
  std::string name;
  std::string summary;  ///< one line for help texts
  Protocol home = Protocol::Mvmoe;  ///< the protocol its paper trains it on (nco-bench's workloads use it)
  bool default_choice = false;      ///< the default of model.backbone (exactly one backbone)
  /// Reads the features and context of one variant (model.task), not the multi-task layout.
  bool single_task = false;
  /// Its encoder FFNs are mixtures of experts (model.experts and model.topk apply).
  bool mixture_of_experts = false;

  OfficialFormat official = OfficialFormat::None;  ///< its official checkpoints' layout
  /// What its official POMO-family checkpoints hold besides MTPOMO's tensors, which tells the
  /// backbones of that layout apart: MVMoE-L's decoder gate (decoder.dense_or_moe), ReLD's decoder
  /// feed-forward (decoder.feed_forward).
  bool official_decoder_gate = false;
  bool official_decoder_ffn = false;

  /// How its training batch couples: shards of a batch are independent (None), add up their
  /// per-expert balance sums in lockstep (BalanceSums), and also share the batch-level gate and
  /// its branch draws (SharedGate).
  BatchCoupling training_coupling = BatchCoupling::None;
  /// Its evaluation of an instance depends on the rest of the batch or on draws made in order
  /// (MVMoE-L's batch-mean gate and per-step branch draws), so evaluation chunks run one after
  /// another from one generator.
  bool couples_eval_batch = false;

  std::any build;  ///< the models layer's factory (model::BackboneFactory)
};

/// One context module: how the decoder query is built from [h_last, C_t].
struct ContextInfo {
  std::string name;
  std::string summary;
  std::any build;  ///< the models layer's factory (model::ContextModuleFactory)
};

/// One query-strategy preset: an attention mask and a context module, under a name.
struct StrategyPreset {
  std::string name;
  std::string summary;
  AttentionMask mask = AttentionMask::Feasible;
  std::string context;
  /// What the original solvers decode with (PRE): the default of model.strategy, what official
  /// checkpoints are read as and the only strategy they can be written back in.
  bool original = false;
  /// One of the paper's ablations rather than a strategy it proposes or compares (nco-bench's
  /// `--strategy all` leaves these out).
  bool ablation = false;
};

NamedRegistry<BackboneInfo>& backbone_registry();
NamedRegistry<ContextInfo>& context_registry();
NamedRegistry<StrategyPreset>& strategy_registry();

/// Registration; a preset's context module must be registered first.
void register_backbone(BackboneInfo info);
void register_context_module(ContextInfo info);
void register_strategy(StrategyPreset preset);

/// The entry of `name`. Throws ConfigError naming the known backbones.
const BackboneInfo& backbone_info(const std::string& name);
std::vector<std::string> backbone_names();
/// The backbones whose official checkpoints nco reads.
std::vector<std::string> official_backbone_names();
const BackboneInfo& default_backbone();
/// The backbones of `format` whose official checkpoints hold these optional tensors.
const BackboneInfo* official_backbone_with(OfficialFormat format, bool mixture_of_experts, bool decoder_gate,
                                           bool decoder_ffn);

/// The presets that are not ablations: the strategies the paper compares.
std::vector<std::string> compared_strategy_names();

std::vector<std::string> context_module_names();
const ContextInfo& context_info(const std::string& name);

/// A query strategy is two orthogonal choices: the attention mask, and the context module that
/// builds the query from [h_last, C_t] (see query.h).
struct QueryStrategy {
  AttentionMask mask = AttentionMask::Feasible;
  std::string context;  ///< a registered context module

  /// The registered preset of `name`. Throws ConfigError naming the presets.
  static QueryStrategy preset(const std::string& name);
  static std::vector<std::string> preset_names();
  /// The original solvers' strategy (PRE): see StrategyPreset::original.
  static QueryStrategy original();
  /// The preset's name, or "<mask>+<context>" for a combination no preset names.
  std::string name() const;
  bool operator==(const QueryStrategy& o) const { return mask == o.mask && context == o.context; }
};

}  // namespace nco::model
