// The first layer of every context module, a linear map of h_C = [h_last, C_t], with a second way
// to compute it for factored decoding (DecoderImpl::set_factored). h_last is the embedding of each
// trajectory's current node, one of the batch's N+1 node embeddings, so
//   W [h_last, C_t] + b = (W_h H + b)[current node] + W_C C_t,
// where W_h and W_C are the weight's columns of h_last and of C_t: the d x d half is applied once
// per rollout to the N+1 nodes (prepare), and each step gathers its rows and adds the narrow
// product of the constraint variables, instead of multiplying the (B P) x (d + m) rows at every
// step. Same math; float sums in another order (about 1e-7 relative), so the per-step product
// stays the default where the official code's bits are the point.
#pragma once

#include <torch/nn/modules/linear.h>

#include "models/row_gather.h"

namespace nco::model {

class NodeSplitLinear {
 public:
  /// `layer` maps d + m -> out (registered by its owner under its official name).
  explicit NodeSplitLinear(torch::nn::Linear layer) : layer_(std::move(layer)) {}

  /// The plain layer on h_C = [h_last, C_t] (B, P, d) and (B, P, m).
  at::Tensor operator()(const at::Tensor& h_last, const at::Tensor& context);
  /// Keeps W_h H + b for the node embeddings H (B, N+1, d); undefined forgets them.
  void prepare(const at::Tensor& encoded);
  /// The layer at the current nodes (B, P) of `encoded`: from the prepared rows where prepared,
  /// else the plain layer on their embeddings.
  at::Tensor at(const at::Tensor& encoded, const at::Tensor& nodes, const at::Tensor& context);

 private:
  torch::nn::Linear layer_;
  GatheredRows node_rows_;  ///< W_h H + b (B, N+1, out) while prepared
};

}  // namespace nco::model
