// Node features of the RouteFinder-protocol models, built from an Instance. Infinite values
// (no limit, open windows) become 0, as in RouteFinder's init embeddings.
#pragma once

#include <ATen/core/Tensor.h>

#include "envs/instance.h"

namespace nco::model {

/// RF-TE: depot [open, x, y, distance_limit, depot_tw_end] (B, 1, 5); customers
/// [x, y, delivery, pickup, tw_start, tw_end, service] (B, N, 7).
std::pair<at::Tensor, at::Tensor> routefinder_features(const Instance& inst);

/// RouteFinder's MTPOMO/MVMoE and CaDA: customers [delivery, pickup, tw_start, tw_end, service, x, y]
/// (B, N, 7); the depot [x, y] (B, 1, 2), and with `with_limit` [x, y, distance_limit] (CaDA).
std::pair<at::Tensor, at::Tensor> baseline_features(const Instance& inst, bool with_limit);

/// CaDA's constraint prompt input: [1 - O, O, TW, L, B] per instance (B, 5).
at::Tensor cada_prompt_flags(const Instance& inst);

}  // namespace nco::model
