// Where every search of nco starts: the greedy POMO rollout from each start node, as plain
// greedy decoding makes it (bit for bit), and the state just after the starts, from which a
// search decodes again.
#pragma once

#include <cstdint>

#include "envs/env.h"
#include "models/model.h"

namespace nco::search {

/// Completes every trajectory of `env` greedily, as a greedy rollout does; counts decoder calls.
void greedy_to_end(model::RoutingModelImpl& model, Env& env, int64_t& calls);

struct PomoStart {
  Env started;  ///< after the depot and the POMO start of every trajectory, not decoded further
  Env greedy;   ///< the same trajectories decoded greedily to their end
};

/// The greedy POMO rollout of the batch the model has begun (model.begin on `instance`).
PomoStart greedy_pomo(model::RoutingModelImpl& model, const Instance& instance, const EnvOptions& options, int64_t& calls);

}  // namespace nco::search
