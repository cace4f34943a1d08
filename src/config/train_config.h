// The train.* section of a run configuration.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "problem/variant.h"

namespace nco::train {

struct TrainConfig {
  int64_t epochs = 1;
  int64_t instances_per_epoch = 1000;
  int64_t batch_size = 64;
  std::string optimizer = "adam";   ///< adam (coupled L2 weight decay) or adamw
  double lr = 1e-4, weight_decay = 1e-6;
  std::vector<int64_t> milestones;  ///< epochs after which the lr is multiplied by gamma
  double gamma = 0.1;
  std::optional<double> grad_clip;  ///< max global gradient norm
  int threads = 0;                  ///< cores for the shards' workers; 0: every core
  int64_t shards = 0;               ///< batch shards; 0: automatic (see training_shards)
  int64_t saved_activations_mib = 1024;  ///< decoder activations a step keeps instead of recomputing (per process)
  bool factored_decoding = true;        ///< decoder linears of node embeddings once per batch (DecoderImpl::set_factored)
  bool fast_attention = false;          ///< the glimpse's fused kernels in training (DecoderArithmetic::Fast under autograd)
  bool fast_encoder = true;             ///< with fast_attention, the encoders' self-attention fused under autograd too
  bool fast_pointer = true;             ///< with fast_attention, the decoder's pointer fused under autograd too
  bool per_instance_variants = false;  ///< mixed batches (RouteFinder) or one variant per batch (MVMoE)
  std::string reward_normalization = "none";  ///< none | exponential (RouteFinder)
  double reward_norm_alpha = 0.25;
  std::string reward_grouping = "routefinder";
  int64_t log_every = 10;           ///< steps per metrics row
  int64_t checkpoint_every = 0;     ///< epochs between kept epoch-N checkpoints (0: none; `last` always)
  int64_t checkpoint_every_steps = 0;  ///< also refresh `last` every this many steps (0: at epoch ends only)
  int64_t validate_every = 1;       ///< epochs between validations (0: never)
  int64_t validation_size = 0;      ///< generated validation instances per variant (0: none)
  std::vector<Variant> validation_variants;  ///< variants of the generated validation sets
  std::vector<std::string> validation_files;
  std::vector<std::string> validation_references;  ///< aligned with validation_files ("none": no reference)
  bool validation_aug = false;

  int64_t batches_per_epoch() const { return (instances_per_epoch + batch_size - 1) / batch_size; }
};

void add_train_keys(ConfigSchema& schema);

/// Reads and checks train.*; `protocol` sets the default variant sampling.
TrainConfig read_train_config(const Config& config, Protocol protocol);

}  // namespace nco::train
