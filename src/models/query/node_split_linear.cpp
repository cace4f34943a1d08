#include "models/query/node_split_linear.h"

#include <torch/types.h>

#include "models/blocks.h"

namespace nco::model {

at::Tensor NodeSplitLinear::operator()(const at::Tensor& h_last, const at::Tensor& context) {
  return layer_(torch::cat({h_last, context}, 2));
}

void NodeSplitLinear::prepare(const at::Tensor& encoded) {
  if (!encoded.defined()) {
    node_rows_ = GatheredRows();
    return;
  }
  const auto& w = layer_->weight;
  const int64_t d = encoded.size(2);
  auto rows = torch::matmul(encoded, w.narrow(1, 0, d).t());
  if (layer_->bias.defined()) rows = rows + layer_->bias;
  node_rows_ = GatheredRows(rows);
}

at::Tensor NodeSplitLinear::at(const at::Tensor& encoded, const at::Tensor& nodes, const at::Tensor& context) {
  if (!node_rows_.defined()) return (*this)(embeddings_at(encoded, nodes), context);
  const auto& w = layer_->weight;
  const int64_t d = encoded.size(2);
  return node_rows_.at(nodes) + torch::matmul(context, w.narrow(1, d, w.size(1) - d).t());
}

}  // namespace nco::model
