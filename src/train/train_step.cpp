#include "train/train_step.h"

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>
#include <torch/optim/adam.h>
#include <torch/optim/adamw.h>
#include <torch/nn/utils/clip_grad.h>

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
  o.arithmetic = train.fast_attention ? model::DecoderArithmetic::Fast : model::DecoderArithmetic::Official;
  o.fast_encoder = train.fast_attention && train.fast_encoder;
  o.fast_pointer = train.fast_attention && train.fast_pointer;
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

namespace {

/// What a sharded step works on: the model and its replicas, the shard layout, the step's settings.
struct ShardSetup {
  model::RoutingModelImpl& model;
  const std::vector<std::shared_ptr<model::RoutingModelImpl>>& replicas;  ///< shards 1..S-1 (none across ranks)
  int64_t shards;
  int workers;
  Communicator* communicator;
  RewardNormalizer* normalizer;
  const TrainConfig& train;
  const EnvConfig& env;
  const Instance& batch;
};

/// One training step of a batch cut into shards, each rolled out on its own model replica (or its
/// own rank) and back-propagated there; the gradients are summed into the model before its
/// optimizer step. The shards' draws are fixed by the run's generator alone.
class ShardedStep {
 public:
  ShardedStep(const ShardSetup& setup, at::Generator& gen) : s_(setup), b_(setup.batch.batch()) {
    // The shards this process rolls out: all of them, or its rank's.
    if (s_.communicator) {
      local_.push_back(s_.communicator->rank());
    } else {
      for (int64_t s = 0; s < s_.shards; ++s) local_.push_back(s);
    }
    // One seed per shard from the run's generator: the shards' draws are fixed by the run's state
    // alone (so resumes stay exact), whatever order the workers take them in, and on every rank.
    seeds_ = torch::randint(int64_t{1} << 62, {s_.shards}, gen, torch::kLong);
    // MVMoE-L's branch draws: one stream, the same on every shard and rank.
    share_gate_ = model::training_shards_share_gate(s_.model.config());
    branch_seed_ = share_gate_ ? torch::randint(int64_t{1} << 62, {1}, gen, torch::kLong).item<int64_t>() : 0;
    rollouts_.resize(static_cast<std::size_t>(s_.shards));
    begin_.resize(static_cast<std::size_t>(s_.shards) + 1);
    for (int64_t s = 0; s <= s_.shards; ++s) begin_[static_cast<std::size_t>(s)] = s * b_ / s_.shards;
    shard_loss_.assign(static_cast<std::size_t>(s_.shards), 0.0);
  }

  /// Independent shards: roll out, take the batch's advantages, back-propagate.
  void run_independent() {
    run_tasks(static_cast<int64_t>(local_.size()), s_.workers, [&](int64_t k, int) {
      const int64_t s = local_[static_cast<std::size_t>(k)];
      auto run = shard_rollout(s);
      while (!run.done()) run.step();
      rollouts_[static_cast<std::size_t>(s)] = run.finish();
    });
    whole_batch_advantage();
    run_tasks(static_cast<int64_t>(local_.size()), s_.workers, [&](int64_t k, int) {
      const int64_t s = local_[static_cast<std::size_t>(k)];
      const auto loss = policy_loss(s);
      loss.backward();
      shard_loss_[static_cast<std::size_t>(s)] = loss.item<double>();
    });
  }

  /// Shards coupled through MoE balance sums decode in lockstep: the batch would run until its
  /// last trajectory is done (finished rows choosing the depot), so every shard makes as many
  /// decoder calls as the longest and call k lines up across the shards, whose terms are summed.
  /// MVMoE-L's shards also meet at the first decoder call, where its gate takes the batch's mean.
  /// Each shard keeps one thread for the whole step: autograd orders a backward by the sequence
  /// numbers of its graph's nodes, which count per thread, so a graph built on one thread
  /// back-propagates in the same order whatever the worker count.
  void run_in_lockstep() {
    Lockstep ls(s_, local_.size());
    std::vector<std::thread> threads;
    for (const int64_t s : local_) threads.emplace_back([this, &ls, s] { lockstep_shard(s, ls); });
    for (auto& t : threads) t.join();
    if (ls.failure) std::rethrow_exception(ls.failure);
  }

  /// The shards' gradients summed into the model (across the ranks, or from the replicas).
  void gather_gradients() {
    if (s_.communicator) {
      s_.communicator->sum_gradients(s_.model);
      shard_loss_ = s_.communicator->sum(shard_loss_);
      return;
    }
    torch::NoGradGuard no_grad;
    const auto master = s_.model.parameters();
    for (const auto& r : s_.replicas) {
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

  StepStats finish(torch::optim::Optimizer& optimizer) {
    StepStats st = clip_and_step(s_.model, optimizer, s_.train, raw_reward_);
    for (const double l : shard_loss_) st.loss += l;
    st.loss += aux_total_;
    st.aux_loss = aux_total_;
    st.decode_steps = decode_steps_;
    return st;
  }

 private:
  /// What the lockstep shards share: their balance terms, step counts, slots and barrier, MVMoE-L's
  /// gate sums, and the first failure.
  struct Lockstep {
    Lockstep(const ShardSetup& s, std::size_t local)
        : terms(static_cast<std::size_t>(s.shards)), steps(static_cast<std::size_t>(s.shards), 0), slots(s.workers),
          barrier(static_cast<int>(local)), gate_sums(static_cast<std::size_t>(s.shards)) {}
    std::vector<std::vector<model::BalanceTerm>> terms;
    std::vector<int64_t> steps;
    int64_t longest = 0;
    BalanceTotals totals;
    ShardSlots slots;
    ShardBarrier barrier;
    std::vector<at::Tensor> gate_sums;
    at::Tensor gate_total;
    std::mutex failure_mutex;
    std::exception_ptr failure;
    bool failure_is_own = false;
  };

  model::RoutingModelImpl& shard_model(int64_t s) {
    return (s_.communicator || s == 0) ? s_.model : *s_.replicas[static_cast<std::size_t>(s - 1)];
  }

  model::RolloutRun shard_rollout(int64_t s) {
    const auto shard_gen = at::make_generator<at::CPUGeneratorImpl>(static_cast<uint64_t>(seeds_[s].item<int64_t>()));
    const auto i = static_cast<std::size_t>(s);
    return model::RolloutRun(shard_model(s), s_.batch.slice(begin_[i], begin_[i + 1]), sampling(s_.env, s_.train, shard_gen));
  }

  /// The whole batch's raw rewards on every process: each shard's rows, summed with zeros across
  /// the ranks (exact), since the normaliser and the step's figures read the whole batch.
  void whole_batch_advantage() {
    for (const int64_t s : local_) {
      const auto& r = rollouts_[static_cast<std::size_t>(s)];
      // An auxiliary loss would not split; the MoE balance terms are summed apart.
      if (r.aux_loss.item<double>() != 0.0) throw Error("a sharded training step got an auxiliary loss outside the balance sums");
      if (!raw_reward_.defined()) raw_reward_ = torch::zeros({b_, r.cost.size(1)});
      raw_reward_.slice(0, begin_[static_cast<std::size_t>(s)], begin_[static_cast<std::size_t>(s) + 1]).copy_(-r.cost);
      decode_steps_ = std::max(decode_steps_, r.steps);
    }
    if (s_.communicator) raw_reward_ = s_.communicator->sum_tensor(raw_reward_);
    advantage_ = pomo_advantage(raw_reward_, s_.normalizer, s_.batch);
    trajectories_ = static_cast<double>(raw_reward_.numel());
  }

  at::Tensor policy_loss(int64_t s) const {
    const auto i = static_cast<std::size_t>(s);
    return (-advantage_.slice(0, begin_[i], begin_[i + 1]) * rollouts_[i].log_prob).sum() / trajectories_;
  }

  /// MVMoE-L's first decoder call: the shards meet to sum their attention outputs for the gate.
  model::DecoderImpl::LightGateSharing gate_sharing(std::size_t i, Lockstep& ls) {
    model::DecoderImpl::LightGateSharing sharing;
    sharing.batch_instances = b_;
    sharing.branch_gen = at::make_generator<at::CPUGeneratorImpl>(static_cast<uint64_t>(branch_seed_));
    sharing.batch_sum = [this, &ls, i](const at::Tensor& local_sum) {
      ls.gate_sums[i] = local_sum;
      ls.slots.release();
      try {
        ls.barrier.arrive_and_wait([&] {
          at::Tensor total;
          for (const int64_t t : local_) {
            const auto& part = ls.gate_sums[static_cast<std::size_t>(t)];
            total = total.defined() ? total + part : part;
          }
          ls.gate_total = s_.communicator ? s_.communicator->sum_tensor(total) : total;
        });
      } catch (...) {
        ls.slots.acquire();
        throw;
      }
      ls.slots.acquire();
      return ls.gate_total;
    };
    return sharing;
  }

  /// One lockstep shard, on its own thread: roll out, wait for the longest, run to its length,
  /// meet for the batch's advantages and balance totals, back-propagate.
  void lockstep_shard(int64_t s, Lockstep& ls) {
    const auto i = static_cast<std::size_t>(s);
    model::RoutingModelImpl& m = shard_model(s);
    const auto detach = [&] {
      model::collect_balance_terms(m, nullptr);
      if (share_gate_) m.light_decoder().share_light_gate(std::nullopt);
    };
    try {
      std::unique_ptr<model::RolloutRun> run;
      {
        ShardSlots::Held slot(ls.slots);
        model::collect_balance_terms(m, &ls.terms[i]);
        if (share_gate_) m.light_decoder().share_light_gate(gate_sharing(i, ls));
        run = std::make_unique<model::RolloutRun>(shard_rollout(s));
        while (!run->done()) run->step();
        ls.steps[i] = run->steps();
      }
      ls.barrier.arrive_and_wait([&] {
        for (const int64_t t : local_) ls.longest = std::max(ls.longest, ls.steps[static_cast<std::size_t>(t)]);
        if (s_.communicator) ls.longest = s_.communicator->max(ls.longest);
      });
      {
        ShardSlots::Held slot(ls.slots);
        while (run->steps() < ls.longest) run->step();
        rollouts_[i] = run->finish();
        run.reset();
        detach();
      }
      ls.barrier.arrive_and_wait([&] {
        whole_batch_advantage();
        ls.totals = balance_totals(ls.terms, local_, s_.communicator);
        aux_total_ = ls.totals.loss;
      });
      ShardSlots::Held slot(ls.slots);
      const auto loss = policy_loss(s);
      (loss + lifted_balance_loss(ls.terms[i], ls.totals)).backward();
      shard_loss_[i] = loss.item<double>();
    } catch (const ShardAbandoned&) {
      detach();
      const std::lock_guard<std::mutex> lock(ls.failure_mutex);
      if (!ls.failure) ls.failure = std::current_exception();
    } catch (...) {
      detach();
      ls.barrier.abandon();
      const std::lock_guard<std::mutex> lock(ls.failure_mutex);
      if (!ls.failure_is_own) ls.failure = std::current_exception();  // the first real failure, not its echo
      ls.failure_is_own = true;
    }
  }

  const ShardSetup s_;
  const int64_t b_;
  std::vector<int64_t> local_;
  at::Tensor seeds_;
  bool share_gate_ = false;
  int64_t branch_seed_ = 0;
  std::vector<model::Rollout> rollouts_;
  std::vector<int64_t> begin_;
  int64_t decode_steps_ = 0;
  at::Tensor raw_reward_, advantage_;
  double trajectories_ = 0.0;
  std::vector<double> shard_loss_;
  double aux_total_ = 0.0;
};

}  // namespace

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
  model_.train();
  for (auto& r : replicas_) {
    model::copy_weights(model_, *r);
    r->train();
  }
  ShardedStep step({model_, replicas_, shards_, workers_, communicator_, normalizer, train, env, batch}, gen);
  optimizer.zero_grad();
  for (auto& r : replicas_) r->zero_grad();
  if (model::training_shards_sum_balance(model_.config())) {
    step.run_in_lockstep();
  } else {
    step.run_independent();
  }
  step.gather_gradients();
  return step.finish(optimizer);
}

}  // namespace nco::train
