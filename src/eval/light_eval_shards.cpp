#include "eval/light_eval_shards.h"

#include <torch/types.h>
#include <torch/utils.h>

#include <algorithm>
#include <exception>
#include <mutex>
#include <thread>

#include "core/error.h"
#include "models/decoder.h"
#include "runtime/shard_barrier.h"

namespace nco::train {

model::Rollout light_rollout_in_shards(const std::vector<model::RoutingModelImpl*>& models, const Instance& input,
                                       const model::RolloutOptions& options) {
  if (!options.gen) throw Error("light_rollout_in_shards: the rollout needs its generator");
  const int64_t rows = input.batch();
  const int shards = static_cast<int>(std::min<int64_t>(static_cast<int64_t>(models.size()), rows));
  if (shards <= 1) return model::rollout(*models.front(), input, options);

  std::vector<at::Generator> gens;
  for (int s = 0; s < shards; ++s) gens.push_back(options.gen->clone());
  std::vector<at::Tensor> parts(static_cast<std::size_t>(shards));
  at::Tensor whole;
  ShardBarrier barrier(shards);
  std::vector<model::Rollout> out(static_cast<std::size_t>(shards));
  std::mutex failure_mutex;
  std::exception_ptr failure;
  bool failure_is_own = false;

  auto shard = [&](int s) {
    const auto i = static_cast<std::size_t>(s);
    torch::InferenceMode inference;  // thread-local, as the evaluator's own
    model::DecoderImpl& decoder = models[i]->light_decoder();
    model::DecoderImpl::LightGateSharing sharing;
    sharing.batch_instances = rows;
    sharing.branch_gen = gens[i];
    sharing.whole_batch = [&, i](const at::Tensor& local) {
      parts[i] = local;
      barrier.arrive_and_wait([&] { whole = torch::cat(parts, 0); });
      return whole;
    };
    model::RolloutOptions own = options;
    own.gen = gens[i];
    try {
      decoder.share_light_gate(sharing);
      out[i] = model::rollout(*models[i], input.slice(rows * s / shards, rows * (s + 1) / shards), own);
      decoder.share_light_gate(std::nullopt);
    } catch (const ShardAbandoned&) {
      decoder.share_light_gate(std::nullopt);
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
    } catch (...) {
      decoder.share_light_gate(std::nullopt);
      barrier.abandon();
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure_is_own) failure = std::current_exception();  // the first real failure, not its echo
      failure_is_own = true;
    }
  };
  std::vector<std::thread> threads;
  for (int s = 1; s < shards; ++s) threads.emplace_back(shard, s);
  shard(0);
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);

  // One rollout of the whole input decodes until its last row is done, drawing once per decoder
  // call: as often as the longest shard, whose generator therefore ends where it would.
  std::size_t longest = 0;
  for (std::size_t i = 1; i < out.size(); ++i) {
    if (out[i].steps > out[longest].steps) longest = i;
  }
  at::Generator caller = *options.gen;  // a handle: setting its state sets the caller's generator
  caller.set_state(gens[longest].get_state());
  model::Rollout merged;
  merged.steps = out[longest].steps;
  std::vector<at::Tensor> costs, actions;
  int64_t length = 0;
  for (const auto& r : out) length = std::max<int64_t>(length, r.actions.size(2));
  for (auto& r : out) {
    costs.push_back(r.cost);
    actions.push_back(torch::constant_pad_nd(r.actions, {0, length - r.actions.size(2)}, 0));
  }
  merged.cost = torch::cat(costs, 0);
  merged.actions = torch::cat(actions, 0);
  return merged;
}

}  // namespace nco::train
