// How much PRE hides. Along given tours (a model's, or the reference solutions), at every state
// in which the next node is chosen and some customer is still unvisited, the fraction of the
// unvisited customers that the feasibility mask rules out: exactly the nodes FGE's attention
// still sees and PRE's does not. Reported overall and per env rule (a node can be ruled out by
// several rules at once, so the rule fractions may sum to more than the whole).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <ATen/core/Tensor.h>

#include "envs/env.h"
#include "envs/instance.h"
#include "problem/solutions.h"
#include "models/model.h"

namespace nco::train {

struct MaskStats {
  double hidden_fraction = std::numeric_limits<double>::quiet_NaN();  ///< mean over the states of hidden / unvisited
  double unvisited = std::numeric_limits<double>::quiet_NaN();        ///< mean unvisited customers per state
  double hidden = std::numeric_limits<double>::quiet_NaN();           ///< mean unvisited infeasible customers per state
  std::vector<double> rule_fraction;  ///< per rule of MaskReport::rules: mean of (unvisited ruled out by it) / unvisited
  int64_t states = 0;                 ///< states counted (those with an unvisited customer)
};

struct MaskReport {
  std::vector<std::string> rules;  ///< the env's rules in its order, "visited" and "depot" left out
  std::vector<MaskStats> instances;
};

/// Replays `tours` (B, T) int64, row b = [0, first node, ..., 0] padded with 0, through the env
/// (one trajectory per instance). Throws DataError if the rows do not match the instances or
/// name a node that does not exist.
MaskReport mask_statistics(const Instance& instances, const at::Tensor& tours, EnvOptions env = {});

/// Reference solutions as tour rows for mask_statistics.
at::Tensor tour_rows(const SolutionSet& solutions);

/// A model's greedy tours, the best POMO start of each instance (eval mode, no augmentation),
/// as tour rows for mask_statistics.
at::Tensor best_greedy_tours(model::RoutingModelImpl& model, const Instance& instances, const EnvOptions& env,
                             uint64_t seed = 2024);

}  // namespace nco::train
