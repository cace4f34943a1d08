#include "train/train_step.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>

#include "envs/generator.h"
#include "core/error.h"
#include "models/model_config.h"
#include "models/policy.h"
#include "train/distributed.h"
#include "train/thread_layout.h"

namespace nco::train {

TrainingBatch draw_training_batch(const EnvConfig& env, const TrainConfig& train, int64_t batch_size, at::Generator& gen) {
  TrainingBatch out;
  if (train.per_instance_variants) {
    out.variants = sample_variants(env.variants, batch_size, gen);
    out.label = "mixed";
  } else {
    const auto pick = torch::randint(static_cast<int64_t>(env.variants.size()), {1}, gen, torch::kLong).item<int64_t>();
    out.variants.assign(static_cast<std::size_t>(batch_size), env.variants[static_cast<std::size_t>(pick)]);
    out.label = out.variants.front().name();
  }
  out.instances = generate({env.protocol, env.size, env.capacity, env.duration_limit_cap}, out.variants, gen);
  return out;
}

std::unique_ptr<torch::optim::Optimizer> make_optimizer(const TrainConfig& train, torch::nn::Module& model) {
  if (train.optimizer == "adam") {
    return std::make_unique<torch::optim::Adam>(model.parameters(),
                                                torch::optim::AdamOptions(train.lr).weight_decay(train.weight_decay));
  }
  return std::make_unique<torch::optim::AdamW>(model.parameters(),
                                               torch::optim::AdamWOptions(train.lr).weight_decay(train.weight_decay));
}

std::unique_ptr<RewardNormalizer> make_reward_normalizer(const TrainConfig& train) {
  if (train.reward_normalization != "exponential") return nullptr;
  return std::make_unique<RewardNormalizer>(train.reward_norm_alpha, parse_reward_grouping(train.reward_grouping));
}

namespace {

model::RolloutOptions sampling(const EnvConfig& env, at::Generator gen) {
  model::RolloutOptions o;
  o.decode = model::Decode::Sample;
  o.env.pomo_size = env.pomo_size;
  o.gen = std::move(gen);
  return o;
}

// The (optionally normalised) reward minus the POMO shared baseline, per trajectory.
at::Tensor pomo_advantage(const at::Tensor& raw_reward, RewardNormalizer* normalizer, const Instance& batch) {
  const auto reward = normalizer ? normalizer->normalize(raw_reward, batch) : raw_reward;
  return reward - reward.mean(1, true);
}

// With the gradients in place: clip, step, and the reward figures of the step.
StepStats clip_and_step(torch::nn::Module& model, torch::optim::Optimizer& optimizer, const TrainConfig& train,
                        const at::Tensor& raw_reward) {
  StepStats s;
  s.grad_norm = torch::nn::utils::clip_grad_norm_(model.parameters(), train.grad_clip ? *train.grad_clip : INFINITY);
  optimizer.step();
  s.mean_reward = raw_reward.mean().item<double>();
  s.best_reward = std::get<0>(raw_reward.max(1)).mean().item<double>();
  return s;
}

}  // namespace

StepStats reinforce_update(model::RoutingModelImpl& model, torch::optim::Optimizer& optimizer, RewardNormalizer* normalizer,
                           const TrainConfig& train, const Instance& batch, const model::Rollout& r) {
  const auto raw_reward = -r.cost;
  const auto loss = (-pomo_advantage(raw_reward, normalizer, batch) * r.log_prob).mean() + r.aux_loss;
  optimizer.zero_grad();
  loss.backward();
  StepStats s = clip_and_step(model, optimizer, train, raw_reward);
  s.loss = loss.item<double>();
  s.aux_loss = r.aux_loss.item<double>();
  s.decode_steps = r.steps;
  return s;
}

StepStats reinforce_step(model::RoutingModelImpl& model, torch::optim::Optimizer& optimizer, RewardNormalizer* normalizer,
                         const TrainConfig& train, const EnvConfig& env, const Instance& batch, at::Generator& gen) {
  model.train();
  return reinforce_update(model, optimizer, normalizer, train, batch, model::rollout(model, batch, sampling(env, gen)));
}

int64_t training_shards(const TrainConfig& train, const model::ModelConfig& model) {
  const bool separable = model::training_batch_separable(model);
  if (train.shards == 0) return separable ? std::min<int64_t>(2, train.batch_size) : 1;
  if (train.shards > 1 && !separable) {
    throw ConfigError("train.shards=" + std::to_string(train.shards) + ": backbone " + model.backbone +
                      (model.norm == "batch" ? " with batch norm" : "") +
                      " couples the instances of a batch (MoE load-balancing losses, MVMoE-L's per-batch draws or batch "
                      "statistics), so its batch cannot be split; use train.shards=1");
  }
  if (train.shards > train.batch_size) {
    throw ConfigError("train.shards=" + std::to_string(train.shards) + " is more than train.batch_size=" +
                      std::to_string(train.batch_size));
  }
  return train.shards;
}

ReinforceStep::ReinforceStep(model::RoutingModelImpl& model, int64_t shards, int workers, Communicator* communicator)
    : model_(model), shards_(shards), workers_(workers), communicator_(communicator) {
  if (communicator_) {
    if (shards_ != communicator_->world()) {
      throw ConfigError("distributed training runs one shard per rank: train.shards=" + std::to_string(shards_) +
                        " with " + std::to_string(communicator_->world()) + " ranks");
    }
    return;  // this rank's shard runs on the model itself
  }
  for (int64_t s = 1; s < shards_; ++s) replicas_.push_back(model::replicate(model_));
}

StepStats ReinforceStep::run(torch::optim::Optimizer& optimizer, RewardNormalizer* normalizer, const TrainConfig& train,
                             const EnvConfig& env, const Instance& batch, at::Generator& gen) {
  if (shards_ == 1 && !communicator_) return reinforce_step(model_, optimizer, normalizer, train, env, batch, gen);
  const int64_t b = batch.batch();
  if (b < shards_) throw Error("a training batch of " + std::to_string(b) + " instances cannot make " + std::to_string(shards_) + " shards");
  // The shards this process rolls out: all of them, or its rank's.
  std::vector<int64_t> local;
  if (communicator_) {
    local.push_back(communicator_->rank());
  } else {
    for (int64_t s = 0; s < shards_; ++s) local.push_back(s);
  }
  auto shard_model = [&](int64_t s) -> model::RoutingModelImpl& {
    return (communicator_ || s == 0) ? model_ : *replicas_[static_cast<std::size_t>(s - 1)];
  };
  model_.train();
  for (auto& r : replicas_) {
    model::copy_weights(model_, *r);
    r->train();
  }
  // One seed per shard from the run's generator: the shards' draws are fixed by the run's state
  // alone (so resumes stay exact), whatever order the workers take them in, and on every rank.
  const auto seeds = torch::randint(int64_t{1} << 62, {shards_}, gen, torch::kLong);
  std::vector<model::Rollout> rollouts(static_cast<std::size_t>(shards_));
  std::vector<int64_t> begin(static_cast<std::size_t>(shards_) + 1);
  for (int64_t s = 0; s <= shards_; ++s) begin[static_cast<std::size_t>(s)] = s * b / shards_;
  run_tasks(static_cast<int64_t>(local.size()), workers_, [&](int64_t k, int) {
    const int64_t s = local[static_cast<std::size_t>(k)];
    const auto i = static_cast<std::size_t>(s);
    const auto shard_gen = at::make_generator<at::CPUGeneratorImpl>(static_cast<uint64_t>(seeds[s].item<int64_t>()));
    rollouts[i] = model::rollout(shard_model(s), batch.slice(begin[i], begin[i + 1]), sampling(env, shard_gen));
  });

  // The whole batch's raw rewards on every process: each shard's rows, summed with zeros across
  // the ranks (exact), since the normaliser and the step's figures read the whole batch.
  int64_t decode_steps = 0;
  at::Tensor raw_reward;
  for (const int64_t s : local) {
    const auto& r = rollouts[static_cast<std::size_t>(s)];
    // A loss taken over the whole batch (MoE balancing) would not split; such backbones are
    // registered as coupling their batch and never get here.
    if (r.aux_loss.item<double>() != 0.0) throw Error("a sharded training step got an auxiliary loss; the backbone must use train.shards=1");
    if (!raw_reward.defined()) raw_reward = torch::zeros({b, r.cost.size(1)});
    raw_reward.slice(0, begin[static_cast<std::size_t>(s)], begin[static_cast<std::size_t>(s) + 1]).copy_(-r.cost);
    decode_steps = std::max(decode_steps, r.steps);
  }
  if (communicator_) raw_reward = communicator_->sum_tensor(raw_reward);
  const auto advantage = pomo_advantage(raw_reward, normalizer, batch);
  const double trajectories = static_cast<double>(raw_reward.numel());
  std::vector<double> shard_loss(static_cast<std::size_t>(shards_), 0.0);
  optimizer.zero_grad();
  for (auto& r : replicas_) r->zero_grad();
  run_tasks(static_cast<int64_t>(local.size()), workers_, [&](int64_t k, int) {
    const auto i = static_cast<std::size_t>(local[static_cast<std::size_t>(k)]);
    const auto share = advantage.slice(0, begin[i], begin[i + 1]);
    const auto loss = (-share * rollouts[i].log_prob).sum() / trajectories;
    loss.backward();
    shard_loss[i] = loss.item<double>();
  });
  if (communicator_) {
    communicator_->sum_gradients(model_);
    shard_loss = communicator_->sum(shard_loss);
  } else {
    torch::NoGradGuard no_grad;
    const auto master = model_.parameters();
    for (const auto& r : replicas_) {
      const auto theirs = r->parameters();
      for (std::size_t p = 0; p < master.size(); ++p) {
        if (!theirs[p].grad().defined()) continue;
        if (master[p].grad().defined()) {
          master[p].mutable_grad().add_(theirs[p].grad());
        } else {
          master[p].mutable_grad() = theirs[p].grad().clone();
        }
      }
    }
  }
  StepStats st = clip_and_step(model_, optimizer, train, raw_reward);
  for (const double l : shard_loss) st.loss += l;
  st.decode_steps = decode_steps;
  return st;
}

}  // namespace nco::train
