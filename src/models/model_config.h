// The model.* section of a run configuration: backbone, query strategy and dimensions.
// Torch-free, so configs are checked without building a model.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "envs/variant.h"

namespace nco::model {

/// The decoder attention mask of a query strategy: `feasible` (PRE) hides visited and currently
/// infeasible nodes, `unvisited` (FGE) only visited ones. `feasible_bias` is what CaDA's official
/// code does, neither PRE nor FGE: it adds the boolean feasibility mask to the scores (+1 on
/// feasible nodes, nothing hidden); kept so CaDA's published numbers can be reproduced.
enum class AttentionMask { Feasible, Unvisited, FeasibleBias };

/// A query strategy is two orthogonal choices: the attention mask, and the context module that
/// builds the query from [h_last, C_t] (concat, carm, pre_linear, post_linear; see query.h).
struct QueryStrategy {
  AttentionMask mask = AttentionMask::Feasible;
  std::string context = "concat";

  /// pre, fge, carm, pre_carm, fge_prelinear, fge_postlinear. Throws ConfigError otherwise.
  static QueryStrategy preset(const std::string& name);
  static std::vector<std::string> preset_names();
  /// The preset's name, or "<mask>+<context>" for a combination no preset names.
  std::string name() const;
};

AttentionMask parse_attention_mask(const std::string& name);
std::string attention_mask_name(AttentionMask mask);

/// Everything that determines a model's architecture.
struct ModelConfig {
  Protocol protocol = Protocol::Mvmoe;  ///< the env protocol the model reads (features, context)
  std::string backbone = "mtpomo";
  QueryStrategy strategy;
  int64_t embedding = 128, heads = 8, encoder_layers = 6, ff_hidden = 512;
  double logit_clipping = 10.0;
  int64_t experts = 4, topk = 2;
  std::string norm;               ///< "" = the backbone's default
  bool idt = true;                ///< ReLD's identity mapping (false: the "CARM w/o IDT" ablation)
  /// CARM/PreLinear residual joins the attention output after its output projection (the most likely
  /// reading, docs/PROTOCOLS.md §6.2) or before it.
  bool residual_before_projection = false;
  /// CARM's W_gamma, W_beta start at zero (CARM then starts as a linear re-parameterisation)
  /// instead of PyTorch's default init (the paper states none).
  bool carm_zero_init = false;
  std::optional<Variant> task;    ///< pomo (single task): the variant whose features and context it reads
};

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

/// The backbones, by name: the one list config validation, help texts and errors read (the
/// torch factories of model.cpp are keyed by the same names; a test keeps the two equal).
struct BackboneInfo {
  std::string name;
  OfficialFormat official;  ///< its official checkpoints' layout
  Protocol home;         ///< the protocol its paper trains it on (nco-bench's workloads use it)
  /// How its training batch couples: shards of a batch are independent (None), add up their
  /// per-expert balance sums in lockstep (BalanceSums), and also share the batch-level gate and
  /// its branch draws (SharedGate).
  BatchCoupling training_coupling;
  /// Its evaluation of an instance depends on the rest of the batch or on draws made in order
  /// (MVMoE-L's batch-mean gate and per-step branch draws), so evaluation chunks run one after
  /// another from one generator.
  bool couples_eval_batch;
};
/// The entry of `name`. Throws ConfigError naming the known backbones.
const BackboneInfo& backbone_info(const std::string& name);
const std::vector<BackboneInfo>& backbone_registry();
std::vector<std::string> official_backbone_names();

/// Whether a training batch of `c` may be split into shards (train.shards): no batch norm (whose
/// statistics couple the instances of a batch).
bool training_batch_separable(const ModelConfig& c);
/// Whether its shards must sum their MoE balance terms (and decode in lockstep to line them up).
bool training_shards_sum_balance(const ModelConfig& c);
/// Whether its shards must also share MVMoE-L's batch-level gate and branch draws.
bool training_shards_share_gate(const ModelConfig& c);
/// Whether evaluation chunks of `c` are independent of each other (and may run concurrently).
bool eval_chunks_independent(const ModelConfig& c);

/// The inner width RouteFinder's SwiGLU block (and CaDA's copy of it) derives from the embedding
/// size, whatever its feed-forward setting says: floor(8 d / 3) rounded up to a multiple of 256
/// (256 at d = 64, 512 at d = 128). docs/PROTOCOLS.md §5.6.
int64_t official_swiglu_width(int64_t embedding_dim);

/// Where `c` cannot be written in its backbone's official layout because the official class would
/// build other shapes (RF-TE or CaDA with model.ff_hidden away from official_swiglu_width): the
/// reason, naming the key; empty where the shapes agree.
std::string official_shape_mismatch(const ModelConfig& c);

/// Declares the model.* keys in `schema`.
void add_model_keys(ConfigSchema& schema);

/// The keys a model file records its architecture with (env.* and model.*): what checkpoints
/// read back, owned here so that the models layer needs nothing of the trainer's schema.
const ConfigSchema& model_file_schema();

/// Reads and checks model.* for a run of `protocol`; a single-task backbone takes its task from
/// model.task or, if that is null, from the single variant of `env_variants`.
ModelConfig read_model_config(const Config& config, Protocol protocol, const std::vector<Variant>& env_variants);

/// key=value assignments that reproduce `c` (how checkpoints record their architecture).
std::vector<std::string> model_config_assignments(const ModelConfig& c);

}  // namespace nco::model
