#include "models/row_gather.h"

#include <torch/autograd.h>
#include <torch/types.h>

#include <cstdint>
#include <vector>

#include "models/blocks.h"

namespace nco::model {

namespace detail {

namespace {

// out += x over d floats, in blocks of a fixed count so that this unit's -O2 vectorises them
// (each element's addition is the same either way; the two never overlap).
void add_into(float* __restrict out, const float* __restrict x, int64_t d) {
  constexpr int64_t block = 16;
  int64_t c = 0;
  for (; c + block <= d; c += block) {
    for (int64_t j = 0; j < block; ++j) out[c + j] += x[c + j];
  }
  for (; c < d; ++c) out[c] += x[c];
}

}  // namespace

void add_gathered_rows(at::Tensor& gradient, const at::Tensor& rows, const at::Tensor& source) {
  const auto src = source.contiguous();
  const int64_t k = rows.numel(), d = gradient.size(1);
  const int64_t* row = rows.data_ptr<int64_t>();
  const float* s = src.data_ptr<float>();
  float* g = gradient.data_ptr<float>();
  // Each destination's contributions summed first, in index order (the dense path's (0 + a) + b
  // is a + b), then added to the buffer once per destination; the buffer starts at +0 as the
  // first dense gradient's zeros do. A destination gathered once (most rows: only rollouts
  // standing on the same node share one) has the sum x, so it takes x directly.
  std::vector<int32_t> count(static_cast<std::size_t>(gradient.size(0)), 0);
  for (int64_t i = 0; i < k; ++i) ++count[static_cast<std::size_t>(row[i])];
  std::vector<int64_t> slot(static_cast<std::size_t>(gradient.size(0)), -1);
  std::vector<int64_t> destinations;
  std::vector<float> sums;
  for (int64_t i = 0; i < k; ++i) {
    const float* x = s + i * d;
    if (count[static_cast<std::size_t>(row[i])] == 1) {
      add_into(g + row[i] * d, x, d);
      continue;
    }
    int64_t& at = slot[static_cast<std::size_t>(row[i])];
    if (at < 0) {
      at = static_cast<int64_t>(destinations.size());
      destinations.push_back(row[i]);
      sums.insert(sums.end(), x, x + d);
    } else {
      add_into(sums.data() + at * d, x, d);
    }
  }
  for (std::size_t u = 0; u < destinations.size(); ++u) {
    add_into(g + destinations[u] * d, sums.data() + static_cast<int64_t>(u) * d, d);
  }
}

}  // namespace detail

namespace {

using torch::autograd::AutogradContext;
using torch::autograd::tensor_list;

// Passes the table on; its backward returns the rollout's buffer. Only the gathers consume its
// output (and return no gradient for it), so autograd runs it once, after all of them.
class RowTableAnchor : public torch::autograd::Function<RowTableAnchor> {
 public:
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& table, const at::Tensor& gradient) {
    ctx->saved_data["gradient"] = gradient;
    ctx->saved_data["sizes"] = table.sizes().vec();
    ctx->set_materialize_grads(false);  // the gathers hand back no dense gradient: none to fill
    return table.clone();
  }
  static tensor_list backward(AutogradContext* ctx, tensor_list grads) {
    TORCH_INTERNAL_ASSERT(!grads[0].defined(), "GatheredRows: its table reached a gradient other than by the gathers");
    return {ctx->saved_data["gradient"].toTensor().view(ctx->saved_data["sizes"].toIntVector()), at::Tensor()};
  }
};

// One step's rows; the backward adds them to the rollout's buffer and returns no dense gradient.
class RowGather : public torch::autograd::Function<RowGather> {
 public:
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& table, const at::Tensor& nodes, const at::Tensor& gradient) {
    const auto rows = flat_node_rows(nodes, table.size(1));
    ctx->saved_data["rows"] = rows;
    ctx->saved_data["gradient"] = gradient;
    ctx->set_materialize_grads(false);
    return rows_at(table, rows, nodes.size(1));
  }
  static tensor_list backward(AutogradContext* ctx, tensor_list grads) {
    if (grads[0].defined()) {
      auto gradient = ctx->saved_data["gradient"].toTensor();
      const auto rows = ctx->saved_data["rows"].toTensor();
      detail::add_gathered_rows(gradient, rows, grads[0].reshape({rows.numel(), gradient.size(1)}));
    }
    return {at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

}  // namespace

GatheredRows::GatheredRows(const at::Tensor& table) {
  if (!table.requires_grad() || !torch::GradMode::is_enabled() || table.scalar_type() != at::kFloat) {
    table_ = table;
    return;
  }
  const int64_t b = table.size(0), n1 = table.size(1), d = table.size(2);
  gradient_ = torch::zeros({b * n1, d}, table.options().requires_grad(false));
  table_ = RowTableAnchor::apply(table, gradient_);
}

at::Tensor GatheredRows::at(const at::Tensor& nodes) const {
  if (!gradient_.defined()) return embeddings_at(table_, nodes);
  return RowGather::apply(table_, nodes, gradient_);
}

}  // namespace nco::model
