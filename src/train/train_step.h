// One REINFORCE step of the multi-task POMO trainer, apart from the run around it (epochs,
// logging, checkpoints), so that nco-train and nco-bench time exactly the same work:
//   a batch of fresh instances (one variant per batch, or one per instance for mixed batches);
//   a POMO sampling rollout; the reward (optionally normalised); the shared baseline (mean over
//   the POMO trajectories of an instance); loss = mean(-advantage * log p) + MoE aux loss;
//   backward, gradient clipping, the optimizer step.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <ATen/core/Generator.h>
#include <torch/optim/optimizer.h>

#include "problem/env_config.h"
#include "envs/instance.h"
#include "models/model.h"
#include "models/policy.h"
#include "train/reward_normalizer.h"
#include "config/train_config.h"

namespace nco::train {

/// The training batch of one step, drawn from `gen`: its variants (one per instance) and
/// instances. The variant draw comes first, then the instances, as the trainer always did.
struct TrainingBatch {
  std::vector<Variant> variants;
  Instance instances;
  /// The metrics label: the variant's name, or "mixed" for per-instance variants.
  std::string label;
};
TrainingBatch draw_training_batch(const EnvConfig& env, const TrainConfig& train, int64_t batch_size, at::Generator& gen);

/// What one step reports (host numbers, for the metrics interval).
struct StepStats {
  double mean_reward = 0;  ///< mean raw reward over every trajectory
  double best_reward = 0;  ///< mean over instances of the best trajectory's raw reward
  double loss = 0, aux_loss = 0, grad_norm = 0;
  int64_t decode_steps = 0;  ///< env steps of the rollout
};

/// Adam (coupled L2 weight decay) or AdamW over `model`'s parameters, as train.optimizer says.
std::unique_ptr<torch::optim::Optimizer> make_optimizer(const TrainConfig& train, torch::nn::Module& model);
/// RouteFinder's reward normaliser when train.reward_normalization asks for one, else null.
std::unique_ptr<RewardNormalizer> make_reward_normalizer(const TrainConfig& train);

/// The update half of a one-shard step, from a finished training-mode rollout `r` of `model` on
/// `batch` (sampled, or teacher-forced when checking the step against recorded tours): loss =
/// mean(-advantage * log p) + aux loss, zero_grad, backward, clipping, the optimizer step. The
/// gradients stay in the parameters afterwards.
StepStats reinforce_update(model::RoutingModelImpl& model, torch::optim::Optimizer& optimizer, RewardNormalizer* normalizer,
                           const TrainConfig& train, const Instance& batch, const model::Rollout& r);
/// The plain one-shard step: a sampling rollout of `model` in training mode on `batch`, drawing
/// from `gen`, then reinforce_update.
StepStats reinforce_step(model::RoutingModelImpl& model, torch::optim::Optimizer& optimizer, RewardNormalizer* normalizer,
                         const TrainConfig& train, const EnvConfig& env, const Instance& batch, at::Generator& gen);

/// The shards a training batch of `model` is split into: train.shards, or for 0 two where the
/// backbone's loss decomposes over instances, else one. Throws ConfigError for more than one
/// shard on a backbone that couples its batch, or more shards than instances per batch.
int64_t training_shards(const TrainConfig& train, const model::ModelConfig& model);

/// The step, for one model. With one shard it is the plain step above. With S > 1 the batch's
/// instances are cut into S contiguous shards, each rolled out by its own replica of the model
/// with its own generator (seeded from `gen`, one draw per shard and step); the rewards are
/// normalised and the baselines taken over the whole batch (a baseline is per instance anyway);
/// each shard back-propagates its share of the loss, sum over its trajectories of
/// -advantage * log p / (B P); the master sums the shards' gradients in shard order, clips and
/// steps. Shards run concurrently on `workers` threads; the numbers do not depend on how many.
class Communicator;

/// With a Communicator (distributed.h) the shards are the ranks: this process rolls out shard
/// `rank` only, the rewards and the gradients are summed across the ranks, and every rank then
/// takes the same optimizer step: the numbers of a single process running `world` shards.
class ReinforceStep {
 public:
  ReinforceStep(model::RoutingModelImpl& model, int64_t shards, int workers, Communicator* communicator = nullptr);
  StepStats run(torch::optim::Optimizer& optimizer, RewardNormalizer* normalizer, const TrainConfig& train,
                const EnvConfig& env, const Instance& batch, at::Generator& gen);
  int64_t shards() const { return shards_; }

 private:
  model::RoutingModelImpl& model_;
  int64_t shards_;
  int workers_;
  Communicator* communicator_;
  std::vector<std::shared_ptr<model::RoutingModelImpl>> replicas_;  ///< shards 1..S-1
};

}  // namespace nco::train
