// The model.* section of a run configuration: backbone, query strategy and dimensions.
// Torch-free, so configs are checked without building a model.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "problem/variant.h"
#include "catalog/catalog.h"

namespace nco::model {

/// Everything that determines a model's architecture.
struct ModelConfig {
  Protocol protocol = Protocol::Mvmoe;  ///< the env protocol the model reads (features, context)
  std::string backbone;           ///< a registered backbone (catalog.h)
  QueryStrategy strategy = QueryStrategy::original();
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
