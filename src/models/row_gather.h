// A per-rollout table of node rows, gathered at the trajectories' current nodes at every decoding
// step, whose backward sums the steps' row gradients into one buffer.
//
// Gathering with index_select (embeddings_at) gives each step's backward a dense (B, N+1, d)
// gradient: zeros with the step's B x P rows added in, which autograd then adds to the sum of the
// other steps' dense gradients. At N = 50 that is three passes over 1.7 MB per step for 0.8 MB of
// rows (a zero fill, the row additions and the dense sum), about 3 % of an MTPOMO training step.
// Here each step's backward adds only its rows to the rollout's buffer, and the buffer reaches the
// table through one node that runs after every step's backward (it is upstream of all of them).
//
// The same bits as the dense path: a step's contributions to one row are summed first, from zero
// and in index order (as index_add_ sums them into its zeros), and that sum is then added to the
// buffer, in the order the steps' backwards run, which is the order autograd adds their dense
// gradients in; adding a dense gradient's zeros changes nothing.
#pragma once

#include <ATen/core/Tensor.h>

namespace nco::model {

class GatheredRows {
 public:
  GatheredRows() = default;
  /// `table` (B, N+1, d). Where it requires a gradient (and autograd records), the gathers' backward
  /// goes through the rollout's buffer; otherwise they are plain index_selects.
  explicit GatheredRows(const at::Tensor& table);

  bool defined() const { return table_.defined(); }
  /// The rows at `nodes` (B, P) of node indices: (B, P, d), as embeddings_at(table, nodes).
  at::Tensor at(const at::Tensor& nodes) const;

 private:
  at::Tensor table_;     ///< the table, through the anchor node where differentiable
  at::Tensor gradient_;  ///< (B (N+1), d): the steps' row gradients, summed in their backward order
};

namespace detail {
/// gradient (R, d) += the rows `rows` (K) of `source` (K, d) summed per destination row from zero
/// in index order, then added to `gradient` once per destination (the dense path's bits).
void add_gathered_rows(at::Tensor& gradient, const at::Tensor& rows, const at::Tensor& source);
}  // namespace detail

}  // namespace nco::model
