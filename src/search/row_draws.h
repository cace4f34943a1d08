// Sampling whose draws belong to the rows, not to the batch: every row of a search (an instance
// under one augmentation) owns a random stream seeded from (seed, instance, augmentation), and a
// rollout's draws for that row come from its stream alone. So a row's sampled tours do not depend
// on which other rows share its batch, how the evaluator cuts the work into tasks, or how many
// cores run them: what makes a search's results the same for any eval.threads.
#pragma once

#include <cstdint>
#include <vector>

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

namespace nco::search {

/// The seed of row (instance, augmentation) under `seed` (a splitmix64 mix of the three).
uint64_t row_seed(uint64_t seed, int64_t instance, int64_t augmentation);

class RowDraws {
 public:
  /// One stream per row, in row order.
  explicit RowDraws(const std::vector<uint64_t>& seeds);
  int64_t rows() const { return static_cast<int64_t>(streams_.size()); }

  /// Uniform draws in [0, 1): [rows, shape...], row r's from its stream (each call consumes
  /// prod(shape) values of every stream).
  at::Tensor uniforms(at::IntArrayRef shape);

 private:
  std::vector<at::Generator> streams_;
};

/// Draws one node per trajectory from `probs` [B, P, M] by inversion: the first node whose
/// cumulative probability exceeds u [B, P] times the row's total. A node of probability 0 is
/// never drawn (where round-off would pick one, the most probable node is taken instead).
at::Tensor draw_by_inversion(const at::Tensor& probs, const at::Tensor& u);

}  // namespace nco::search
