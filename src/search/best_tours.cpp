#include "search/best_tours.h"

#include <torch/types.h>

#include <limits>
#include <string>

#include "core/error.h"

namespace nco::search {

BestTours::BestTours(int64_t rows, int64_t length)
    : cost_(torch::full({rows}, std::numeric_limits<float>::infinity())), actions_(torch::zeros({rows, length}, torch::kLong)) {}

void BestTours::offer(const at::Tensor& cost, const at::Tensor& actions, const at::Tensor& counts) {
  const int64_t rows = cost_.size(0), length = actions_.size(1), t = actions.size(2);
  if (cost.dim() != 2 || cost.size(0) != rows || actions.size(0) != rows || actions.size(1) != cost.size(1)) {
    throw Error("BestTours: costs [" + std::to_string(rows) + ", P] and actions [" + std::to_string(rows) + ", P, T] expected");
  }
  if (t > length) throw Error("BestTours: a tour of " + std::to_string(t) + " actions exceeds the bound of " + std::to_string(length));
  const auto ranked = counts.defined() ? cost.masked_fill(~counts, std::numeric_limits<float>::infinity()) : cost;
  const auto [cheapest, which] = ranked.min(1);
  auto padded = torch::zeros({rows, length}, torch::kLong);
  padded.slice(1, 0, t).copy_(actions.gather(1, which.view({rows, 1, 1}).expand({rows, 1, t})).squeeze(1));
  // The same tour offered again keeps its first cost: its cost summed over another number of
  // steps (trailing depot stays) may differ in the last bit, which is no improvement.
  const auto better = (cheapest < cost_) & ~(padded == actions_).all(1);
  if (!better.any().item<bool>()) return;
  cost_ = torch::where(better, cheapest, cost_);
  actions_ = torch::where(better.unsqueeze(1), padded, actions_);
}

}  // namespace nco::search
