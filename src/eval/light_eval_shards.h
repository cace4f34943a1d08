// MVMoE-L's evaluation on several cores. Its decoder couples a batch: the dense/MoE gate is the
// mean over the whole batch of the first call's attention output, and every call draws one branch
// for the whole batch from the rollout's generator, so chunks cannot run side by side (each draws
// where the previous one stopped). One chunk's rows can: every shard holds a copy of the
// generator, the shards meet once to assemble the batch's attention outputs for the gate, and
// each then draws the same branches. The result is model::rollout's on the whole chunk, bit for
// bit (a test), and the generator ends where that would leave it.
#pragma once

#include <vector>

#include "envs/instance.h"
#include "models/model.h"
#include "models/policy.h"

namespace nco::train {

/// A greedy rollout of `input` split by instance rows over `models` (one replica per worker,
/// each run on its own thread; more replicas than rows are left idle). Fills the returned
/// Rollout's cost, actions (padded with the depot to the longest shard's length, as a finished
/// row of one rollout would be) and steps. `options.gen` must be set; it is advanced as one
/// rollout of the whole input would advance it.
model::Rollout light_rollout_in_shards(const std::vector<model::RoutingModelImpl*>& models, const Instance& input,
                                       const model::RolloutOptions& options);

}  // namespace nco::train
