// The multi-task POMO trainer (docs/PROTOCOLS.md §5.8, §7): per batch a
// variant (or, for mixed batches, one per instance) and fresh generated instances; a POMO
// sampling rollout; REINFORCE with the shared (mean over POMO) baseline, plus the MoE auxiliary
// loss; optional reward normalisation; Adam/AdamW, MultiStepLR per epoch, gradient clipping.
//
// Every random draw comes from one generator whose state, with the optimizer's, the position in
// the epoch and the metric accumulators, is in each checkpoint: a resumed run ends bitwise where
// an uninterrupted one would.
#pragma once

#include <string>

#include <torch/nn/module.h>

#include "core/config.h"
#include "runtime/run_dir.h"

namespace nco::train {

struct TrainResult {
  bool finished = false;  ///< false: stopped early by a signal (a checkpoint was saved)
  int stop_signal = 0;
  int64_t steps = 0;
  std::string digest;     ///< SHA-256 of the parameters (finished runs)
};

class Communicator;

/// Trains the run configured by `config` in `dir`; `resume` continues from its last checkpoint.
/// With a `communicator` of W ranks (distributed.h) this process is one rank of a data-parallel
/// run: `config` must have train.shards = W; rank 0 alone writes the run directory; every rank
/// ends with the weights a single process with W shards reaches.
TrainResult train(const Config& config, const RunDirectory& dir, bool resume, Communicator* communicator = nullptr);

/// Tests: behave as if a stop signal arrived after `steps` steps (0: never).
void set_stop_after_steps_for_testing(int64_t steps);

/// SHA-256 over the model's parameters, in registration order, as raw bytes.
std::string weights_digest(const torch::nn::Module& model);

}  // namespace nco::train
