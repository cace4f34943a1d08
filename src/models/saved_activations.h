// How much a training step may keep of the decoder's per-step activations for its backward pass.
//
// The glimpse's attention weights (B, H, P, N+1) and the pointer's tanh (B, P, N+1) are cheaper
// to keep than to recompute, but at N = 100 and batch 64 keeping all of
// them costs gigabytes. So the recomputing glimpse and pointer (glimpse.h) keep them while a
// process-wide byte budget lasts and recompute the rest in their backward. The two paths give the
// same bits (the recomputation runs the forward's operations on the forward's inputs: the official
// ones, or under DecoderArithmetic::Fast the fused forward that writes the kept weights out), so
// the budget changes time and memory only, never a number; which steps are kept may differ from
// run to run when shards race for the budget, and that is why it may
// (tests/models/test_fast_training.cpp checks the two paths bit for bit in both arithmetics).
//
// The trainer opens one scope per training step, around every rollout of the step and their
// backward passes (a step's graphs are alive together); outside a scope nothing is kept.
#pragma once

#include <cstdint>

namespace nco::model {

class SavedActivationBudget {
 public:
  /// Lets the decoder keep up to `bytes` of activations until the scope ends (0: recompute all).
  explicit SavedActivationBudget(int64_t bytes);
  ~SavedActivationBudget();
  SavedActivationBudget(const SavedActivationBudget&) = delete;
  SavedActivationBudget& operator=(const SavedActivationBudget&) = delete;

  /// Takes `bytes` from the open scope's budget if the total stays within `share` of it: true if
  /// so (the caller keeps its activations), false if not (it recomputes them). A share below 1
  /// leaves the rest of the budget to activations that save more time per byte. Thread-safe.
  static bool reserve(int64_t bytes, double share = 1.0);
  /// Bytes reserved in the open scope so far (for tests and benchmarks).
  static int64_t reserved();

 private:
  int64_t previous_limit_, previous_used_;
};

}  // namespace nco::model
