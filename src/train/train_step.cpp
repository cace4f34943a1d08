#include "train/train_step.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

#include "envs/generator.h"
#include "core/error.h"
#include "models/decoder.h"
#include "catalog/model_config.h"
#include "models/moe.h"
#include "models/policy.h"
#include "models/saved_activations.h"
#include "runtime/distributed.h"
#include "runtime/shard_barrier.h"
#include "runtime/thread_layout.h"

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

model::RolloutOptions sampling(const EnvConfig& env, const TrainConfig& train, at::Generator gen) {
  model::RolloutOptions o;
  o.decode = model::Decode::Sample;
  o.env.pomo_size = env.pomo_size;
  o.gen = std::move(gen);
  o.factored = train.factored_decoding;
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

// The MoE balance sums of a batch cut into shards: call k's importance and load summed over the
// shards (in shard order) and the ranks (in rank order), [calls, experts] each, and the batch's
// balance loss they give.
struct BalanceTotals {
  at::Tensor importance, load;
  double loss = 0.0;
};

BalanceTotals balance_totals(const std::vector<std::vector<model::BalanceTerm>>& terms, const std::vector<int64_t>& local,
                             Communicator* communicator) {
  const std::size_t calls = terms[static_cast<std::size_t>(local.front())].size();
  for (const int64_t s : local) {
    if (terms[static_cast<std::size_t>(s)].size() != calls) throw Error("the shards made different numbers of MoE calls");
  }
  const auto stacked = [&](int64_t s, bool importance) {
    std::vector<at::Tensor> rows;
    for (const auto& t : terms[static_cast<std::size_t>(s)]) rows.push_back((importance ? t.importance : t.load).detach());
    return torch::stack(rows);
  };
  BalanceTotals out;
  for (const int64_t s : local) {
    out.importance = out.importance.defined() ? out.importance + stacked(s, true) : stacked(s, true);
    out.load = out.load.defined() ? out.load + stacked(s, false) : stacked(s, false);
  }
  if (communicator) {
    out.importance = communicator->sum_tensor(out.importance);
    out.load = communicator->sum_tensor(out.load);
  }
  const auto& first = terms[static_cast<std::size_t>(local.front())];
  for (std::size_t k = 0; k < calls; ++k) out.loss += model::balance_loss(out.importance[k], out.load[k], first[k].coefficient).item<double>();
  return out;
}

// One shard's differentiable share of the batch's balance loss: its own terms lifted to the
// totals, so that its value is the batch's and the shards' gradients sum to the batch's gradient.
at::Tensor lifted_balance_loss(const std::vector<model::BalanceTerm>& terms, const BalanceTotals& totals) {
  at::Tensor loss = torch::zeros({});
  for (std::size_t k = 0; k < terms.size(); ++k) {
    const auto& t = terms[k];
    const auto importance = totals.importance[static_cast<int64_t>(k)], load = totals.load[static_cast<int64_t>(k)];
    loss = loss + model::balance_loss(t.importance + (importance - t.importance).detach(), t.load + (load - t.load).detach(),
                                      t.coefficient);
  }
  return loss;
}

// At most `n` shard threads compute at a time (train.threads); waiting at a barrier frees a slot.
class ShardSlots {
 public:
  explicit ShardSlots(int n) : free_(std::max(1, n)) {}
  void acquire() {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return free_ > 0; });
    --free_;
  }
  void release() {
    const std::lock_guard<std::mutex> lock(mutex_);
    ++free_;
    changed_.notify_one();
  }
  class Held {
   public:
    explicit Held(ShardSlots& slots) : slots_(slots) { slots_.acquire(); }
    ~Held() { slots_.release(); }
    Held(const Held&) = delete;
    Held& operator=(const Held&) = delete;

   private:
    ShardSlots& slots_;
  };

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  int free_;
};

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
  return reinforce_update(model, optimizer, normalizer, train, batch, model::rollout(model, batch, sampling(env, train, gen)));
}

int64_t training_shards(const TrainConfig& train, const model::ModelConfig& model) {
  const bool separable = model::training_batch_separable(model);
  if (train.shards == 0) return separable ? std::min<int64_t>(2, train.batch_size) : 1;
  if (train.shards > 1 && !separable) {
    throw ConfigError("train.shards=" + std::to_string(train.shards) + ": backbone " + model.backbone +
                      " with batch norm couples the instances of a batch through its statistics, so its batch cannot be "
                      "split; use train.shards=1");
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
  // Every graph of the step is alive until its backward: one budget for all of them.
  const model::SavedActivationBudget saved_activations(train.saved_activations_mib << 20);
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
  // MVMoE-L's branch draws: one stream, the same on every shard and rank.
  const bool share_gate = model::training_shards_share_gate(model_.config());
  const auto branch_seed = share_gate ? torch::randint(int64_t{1} << 62, {1}, gen, torch::kLong).item<int64_t>() : 0;
  std::vector<model::Rollout> rollouts(static_cast<std::size_t>(shards_));
  std::vector<int64_t> begin(static_cast<std::size_t>(shards_) + 1);
  for (int64_t s = 0; s <= shards_; ++s) begin[static_cast<std::size_t>(s)] = s * b / shards_;
  const auto shard_rollout = [&](int64_t s) {
    const auto shard_gen = at::make_generator<at::CPUGeneratorImpl>(static_cast<uint64_t>(seeds[s].item<int64_t>()));
    const auto i = static_cast<std::size_t>(s);
    return model::RolloutRun(shard_model(s), batch.slice(begin[i], begin[i + 1]), sampling(env, train, shard_gen));
  };
  // The whole batch's raw rewards on every process: each shard's rows, summed with zeros across
  // the ranks (exact), since the normaliser and the step's figures read the whole batch.
  int64_t decode_steps = 0;
  at::Tensor raw_reward, advantage;
  double trajectories = 0.0;
  const auto whole_batch_advantage = [&] {
    for (const int64_t s : local) {
      const auto& r = rollouts[static_cast<std::size_t>(s)];
      // An auxiliary loss would not split; the MoE balance terms are summed apart.
      if (r.aux_loss.item<double>() != 0.0) throw Error("a sharded training step got an auxiliary loss outside the balance sums");
      if (!raw_reward.defined()) raw_reward = torch::zeros({b, r.cost.size(1)});
      raw_reward.slice(0, begin[static_cast<std::size_t>(s)], begin[static_cast<std::size_t>(s) + 1]).copy_(-r.cost);
      decode_steps = std::max(decode_steps, r.steps);
    }
    if (communicator_) raw_reward = communicator_->sum_tensor(raw_reward);
    advantage = pomo_advantage(raw_reward, normalizer, batch);
    trajectories = static_cast<double>(raw_reward.numel());
  };
  const auto policy_loss = [&](int64_t s) {
    const auto i = static_cast<std::size_t>(s);
    return (-advantage.slice(0, begin[i], begin[i + 1]) * rollouts[i].log_prob).sum() / trajectories;
  };
  std::vector<double> shard_loss(static_cast<std::size_t>(shards_), 0.0);
  double aux_total = 0.0;
  optimizer.zero_grad();
  for (auto& r : replicas_) r->zero_grad();

  if (!model::training_shards_sum_balance(model_.config())) {
    // Independent shards: roll out, take the batch's advantages, back-propagate.
    run_tasks(static_cast<int64_t>(local.size()), workers_, [&](int64_t k, int) {
      const int64_t s = local[static_cast<std::size_t>(k)];
      auto run = shard_rollout(s);
      while (!run.done()) run.step();
      rollouts[static_cast<std::size_t>(s)] = run.finish();
    });
    whole_batch_advantage();
    run_tasks(static_cast<int64_t>(local.size()), workers_, [&](int64_t k, int) {
      const int64_t s = local[static_cast<std::size_t>(k)];
      const auto loss = policy_loss(s);
      loss.backward();
      shard_loss[static_cast<std::size_t>(s)] = loss.item<double>();
    });
  } else {
    // Shards coupled through MoE balance sums decode in lockstep: the batch would run until its
    // last trajectory is done (finished rows choosing the depot), so every shard makes as many
    // decoder calls as the longest and call k lines up across the shards, whose terms are summed.
    // MVMoE-L's shards also meet at the first decoder call, where its gate takes the batch's mean.
    // Each shard keeps one thread for the whole step: autograd orders a backward by the
    // sequence numbers of its graph's nodes, which count per thread, so a graph built on one
    // thread back-propagates in the same order whatever the worker count.
    std::vector<std::vector<model::BalanceTerm>> terms(static_cast<std::size_t>(shards_));
    std::vector<int64_t> steps(static_cast<std::size_t>(shards_), 0);
    int64_t longest = 0;
    BalanceTotals totals;
    ShardSlots slots(workers_);
    ShardBarrier barrier(static_cast<int>(local.size()));
    std::vector<at::Tensor> gate_sums(static_cast<std::size_t>(shards_));
    at::Tensor gate_total;
    // MVMoE-L's first decoder call: the shards meet to sum their attention outputs for the gate.
    const auto gate_sharing = [&](std::size_t i) {
      model::DecoderImpl::LightGateSharing sharing;
      sharing.batch_instances = b;
      sharing.branch_gen = at::make_generator<at::CPUGeneratorImpl>(static_cast<uint64_t>(branch_seed));
      sharing.batch_sum = [&, i](const at::Tensor& local_sum) {
        gate_sums[i] = local_sum;
        slots.release();
        try {
          barrier.arrive_and_wait([&] {
            at::Tensor total;
            for (const int64_t t : local) {
              const auto& part = gate_sums[static_cast<std::size_t>(t)];
              total = total.defined() ? total + part : part;
            }
            gate_total = communicator_ ? communicator_->sum_tensor(total) : total;
          });
        } catch (...) {
          slots.acquire();
          throw;
        }
        slots.acquire();
        return gate_total;
      };
      return sharing;
    };
    std::mutex failure_mutex;
    std::exception_ptr failure;
    bool failure_is_own = false;
    const auto shard = [&](int64_t s) {
      const auto i = static_cast<std::size_t>(s);
      model::RoutingModelImpl& m = shard_model(s);
      try {
        std::unique_ptr<model::RolloutRun> run;
        {
          ShardSlots::Held slot(slots);
          model::collect_balance_terms(m, &terms[i]);
          if (share_gate) m.light_decoder().share_light_gate(gate_sharing(i));
          run = std::make_unique<model::RolloutRun>(shard_rollout(s));
          while (!run->done()) run->step();
          steps[i] = run->steps();
        }
        barrier.arrive_and_wait([&] {
          for (const int64_t t : local) longest = std::max(longest, steps[static_cast<std::size_t>(t)]);
          if (communicator_) longest = communicator_->max(longest);
        });
        {
          ShardSlots::Held slot(slots);
          while (run->steps() < longest) run->step();
          rollouts[i] = run->finish();
          run.reset();
          model::collect_balance_terms(m, nullptr);
          if (share_gate) m.light_decoder().share_light_gate(std::nullopt);
        }
        barrier.arrive_and_wait([&] {
          whole_batch_advantage();
          totals = balance_totals(terms, local, communicator_);
          aux_total = totals.loss;
        });
        ShardSlots::Held slot(slots);
        const auto loss = policy_loss(s);
        (loss + lifted_balance_loss(terms[i], totals)).backward();
        shard_loss[i] = loss.item<double>();
      } catch (const ShardAbandoned&) {
        model::collect_balance_terms(m, nullptr);
        if (share_gate) m.light_decoder().share_light_gate(std::nullopt);
        const std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
      } catch (...) {
        model::collect_balance_terms(m, nullptr);
        if (share_gate) m.light_decoder().share_light_gate(std::nullopt);
        barrier.abandon();
        const std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure_is_own) failure = std::current_exception();  // the first real failure, not its echo
        failure_is_own = true;
      }
    };
    std::vector<std::thread> threads;
    for (const int64_t s : local) threads.emplace_back(shard, s);
    for (auto& t : threads) t.join();
    if (failure) std::rethrow_exception(failure);
  }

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
  st.loss += aux_total;
  st.aux_loss = aux_total;
  st.decode_steps = decode_steps;
  return st;
}

}  // namespace nco::train
