#include "config/train_config.h"

#include "core/error.h"
#include "problem/env_config.h"

namespace nco::train {

void add_train_keys(ConfigSchema& s) {
  s.add({"train.epochs", ValueType::Int, "1", "epochs to train"});
  s.add({"train.instances_per_epoch", ValueType::Int, "1000", "generated training instances per epoch"});
  s.add({"train.batch_size", ValueType::Int, "64", "instances per gradient step (the last batch of an epoch may be smaller)"});
  s.add({"train.optimizer", ValueType::String, "adam",
         "adam (coupled L2 weight decay, what MVMoE and RouteFinder's code use) or adamw (decoupled, CaDA; the paper's "
         "table says AdamW for RF and CaDA)",
         {"adam", "adamw"}});
  s.add({"train.lr", ValueType::Float, "1e-4", "learning rate"});
  s.add({"train.weight_decay", ValueType::Float, "1e-6", "weight decay"});
  s.add({"train.milestones", ValueType::IntList, "[]", "MultiStepLR: epochs after which the lr is multiplied by train.gamma"});
  s.add({"train.gamma", ValueType::Float, "0.1", "MultiStepLR factor"});
  s.add({"train.grad_clip", ValueType::Float, "~", "clip the global gradient norm to this (null: no clipping)", {}, true});
  s.add({"train.threads", ValueType::Int, "0",
         "cores: the batch's shards run on this many single-threaded workers (0: every core; no effect on the numbers)"});
  s.add({"train.shards", ValueType::Int, "0",
         "independent pieces a training batch is split into (each its own rollout and sampling stream, gradients "
         "summed), run concurrently on train.threads workers; the numbers depend on the shards, never on the threads. "
         "MVMoE's shards sum their MoE balance terms per call, decoding in lockstep, and MVMoE-L's also share the batch's "
         "gate and branch draws, so their losses stay the batch's. 0: 2, or 1 under batch norm"});
  s.add({"train.saved_activations_mib", ValueType::Int, "1024",
         "MiB of the decoder's attention weights and pointer activations a training step (per process) keeps for its "
         "backward pass; beyond it they are recomputed there. Time and memory only: the numbers are the same for any "
         "value (0: recompute everything, the least memory)"});
  s.add({"train.factored_decoding", ValueType::Bool, "true",
         "the decoder's linear maps of node embeddings leave the step loop: the query's map of the current node's "
         "embedding is applied to every node once per batch and gathered at each step, and where the pointer scores "
         "the dense head combine's output itself (the original query: PRE, FGE) the combine is folded into the pointer "
         "keys. Same math in another float order (about 1e-7 relative), fewer products per step; false: the official "
         "code's operations, bit for bit"});
  s.add({"train.fast_attention", ValueType::Bool, "true",
         "the decoder's glimpse in nco's own fused kernels during training (models/fast_decoder.h): its forward and "
         "backward passes (AVX-512, or AVX2 + FMA; the backward gives the same bits on both). The same gradients to float round-off "
         "(tests/models/test_fast_training.cpp) and models as good at the same seeds (results/cpu_fast_training/), "
         "not the official bits; where the CPU lacks the instruction set the official path runs. false: the official "
         "code's operations (the default until 2026-12-24; stored runs without this key ran so)",
         {}, false, "false"});
  s.add({"train.fast_encoder", ValueType::Bool, "true",
         "with train.fast_attention: the encoders' self-attention in the same fused kernels during training too, "
         "forward and backward (models/fast_encoder.h; heads 16 wide, AVX-512), and instance norm's outputs laid out "
         "once so each linear map of them is one product over the batch's nodes. The same gradients to float round-off "
         "(tests/models/test_fast_training.cpp) and models as good at the same seeds (results/cpu_fast_encoder/), not "
         "the official bits. false: the encoder at the official operations (the default until 2026-12-24; stored runs "
         "without this key ran so)",
         {}, false, "false"});
  s.add({"train.fast_pointer", ValueType::Bool, "true",
         "with train.fast_attention: the decoder's pointer in nco's fused kernel during training too (models/fast_decoder.h: "
         "the scores, tanh and softmax in one pass per block of rows, kept for the backward, whose score gradient needs no "
         "exponential; AVX-512, or AVX2 + FMA). The same gradients to float round-off (tests/models/test_fast_training.cpp) "
         "and models as good at the same seeds (results/cpu_fast_pointer/), not the official bits; MVMoE's mixture pointer "
         "stays at the official operations. false: the official operations (the default until 2026-12-25; stored runs "
         "without this key ran so)",
         {}, false, "false"});
  s.add({"train.nproc", ValueType::Int, "1",
         "data-parallel processes on this machine (what nco-train --nproc sets; a sweep point's training then runs "
         "nco-train with as many workers)"});
  s.add({"train.dist_timeout", ValueType::Int, "120",
         "data-parallel runs (nco-train --nproc, or torchrun's RANK/WORLD_SIZE): seconds a rank waits for the others at "
         "the rendezvous or a collective before it stops with an error naming the operation"});
  s.add({"train.variant_sampling", ValueType::String, "~",
         "per_batch (one variant per batch: MVMoE, RouteFinder's baselines) or per_instance (mixed batches: RF-TE, "
         "CaDA); null: per_batch on the mvmoe protocol, per_instance on routefinder",
         {"per_batch", "per_instance"}, true});
  s.add({"train.reward_normalization", ValueType::String, "none",
         "none, or exponential: RouteFinder's per-variant running-mean division of the rewards", {"none", "exponential"}});
  s.add({"train.reward_norm_alpha", ValueType::Float, "0.25", "exponential reward normalisation: the running-mean weight"});
  s.add({"train.reward_grouping", ValueType::String, "routefinder",
         "reward normalisation groups: routefinder (its code: O, TW, L with B pooled) or variant (every variant)",
         {"routefinder", "variant"}});
  s.add({"train.log_every", ValueType::Int, "10", "steps per metrics.csv row and progress update"});
  s.add({"train.checkpoint_every", ValueType::Int, "0", "keep checkpoints/epoch-N.pt every this many epochs (0: none)"});
  s.add({"train.checkpoint_every_steps", ValueType::Int, "0",
         "also refresh checkpoints/last.pt every this many steps (0: at epoch ends only)"});
  s.add({"train.validate_every", ValueType::Int, "1", "epochs between validations (0: never)"});
  s.add({"train.validation_size", ValueType::Int, "0",
         "instances of a generated validation set per variant (drawn from seed + 1; 0: none)"});
  s.add({"train.validation_variants", ValueType::StringList, "[]",
         "variants of the generated validation sets ('all': the protocol's); empty: env.variants"});
  s.add({"train.validation_files", ValueType::StringList, "[]", "dataset files (.pkl/.npz) to validate on"});
  s.add({"train.validation_references", ValueType::StringList, "[]",
         "reference solutions of train.validation_files, in the same order ('none' for a file without): validation "
         "then reports optimality gaps as nco-eval computes them; empty: mean costs only"});
  s.add({"train.validation_aug", ValueType::Bool, "false", "validate with x8 augmentation"});
}

TrainConfig read_train_config(const Config& config, Protocol protocol) {
  TrainConfig t;
  auto positive = [&](const char* key) { return config.get_int_at_least(key, 1); };
  auto non_negative = [&](const char* key) { return config.get_int_at_least(key, 0); };
  t.epochs = positive("train.epochs");
  t.instances_per_epoch = positive("train.instances_per_epoch");
  t.batch_size = positive("train.batch_size");
  t.optimizer = config.get_string("train.optimizer");
  t.lr = config.get_float("train.lr");
  t.weight_decay = config.get_float("train.weight_decay");
  if (!(t.lr > 0)) throw ConfigError(config.origin("train.lr") + ": key 'train.lr': must be positive");
  if (t.weight_decay < 0) throw ConfigError(config.origin("train.weight_decay") + ": key 'train.weight_decay': must be >= 0");
  t.milestones = config.get_ints("train.milestones");
  t.gamma = config.get_float("train.gamma");
  if (!config.is_null("train.grad_clip")) {
    t.grad_clip = config.get_float("train.grad_clip");
    if (!(*t.grad_clip > 0)) throw ConfigError(config.origin("train.grad_clip") + ": key 'train.grad_clip': must be positive");
  }
  t.shards = config.get_int_at_least("train.shards", 0);
  t.threads = static_cast<int>(non_negative("train.threads"));
  t.saved_activations_mib = non_negative("train.saved_activations_mib");
  t.factored_decoding = config.get_bool("train.factored_decoding");
  t.fast_attention = config.get_bool("train.fast_attention");
  t.fast_encoder = config.get_bool("train.fast_encoder");
  t.fast_pointer = config.get_bool("train.fast_pointer");
  if (t.saved_activations_mib > (int64_t{1} << 20)) {
    throw ConfigError(config.origin("train.saved_activations_mib") + ": key 'train.saved_activations_mib': at most 1048576 (1 TiB)");
  }
  t.per_instance_variants = config.is_null("train.variant_sampling") ? protocol == Protocol::RouteFinder
                                                                      : config.get_string("train.variant_sampling") == "per_instance";
  t.reward_normalization = config.get_string("train.reward_normalization");
  t.reward_norm_alpha = config.get_float("train.reward_norm_alpha");
  if (!(t.reward_norm_alpha > 0 && t.reward_norm_alpha <= 1)) {
    throw ConfigError(config.origin("train.reward_norm_alpha") + ": key 'train.reward_norm_alpha': must lie in (0, 1]");
  }
  t.reward_grouping = config.get_string("train.reward_grouping");
  t.log_every = positive("train.log_every");
  t.checkpoint_every = non_negative("train.checkpoint_every");
  t.checkpoint_every_steps = non_negative("train.checkpoint_every_steps");
  t.validate_every = non_negative("train.validate_every");
  t.validation_size = non_negative("train.validation_size");
  t.validation_variants = read_variant_list(config, "train.validation_variants", protocol);
  t.validation_files = config.get_strings("train.validation_files");
  t.validation_references = config.get_strings("train.validation_references");
  if (!t.validation_references.empty() && t.validation_references.size() != t.validation_files.size()) {
    throw ConfigError(config.origin("train.validation_references") + ": key 'train.validation_references': " +
                      std::to_string(t.validation_references.size()) + " entries for " +
                      std::to_string(t.validation_files.size()) + " train.validation_files (one each; 'none' for a file without)");
  }
  t.validation_aug = config.get_bool("train.validation_aug");
  return t;
}

}  // namespace nco::train
