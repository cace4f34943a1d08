#include "models/features.h"

#include <torch/types.h>

namespace nco::model {

namespace {

at::Tensor finite_or_zero(const at::Tensor& x) { return torch::where(torch::isfinite(x), x, torch::zeros_like(x)); }

at::Tensor customers(const at::Tensor& per_node) { return finite_or_zero(per_node.slice(1, 1)).unsqueeze(2); }

at::Tensor flag(const at::Tensor& b) { return b.to(torch::kFloat32).unsqueeze(1); }

}  // namespace

std::pair<at::Tensor, at::Tensor> routefinder_features(const Instance& inst) {
  const auto depot_xy = inst.locs.select(1, 0);  // (B, 2)
  const auto depot = torch::cat({flag(inst.open), depot_xy, finite_or_zero(inst.route_limit).unsqueeze(1),
                                 finite_or_zero(inst.tw_end.select(1, 0)).unsqueeze(1)},
                                1)
                         .unsqueeze(1);
  const auto nodes = torch::cat({inst.locs.slice(1, 1), customers(inst.linehaul), customers(inst.backhaul),
                                 customers(inst.tw_start), customers(inst.tw_end), customers(inst.service)},
                                2);
  return {depot, nodes};
}

std::pair<at::Tensor, at::Tensor> baseline_features(const Instance& inst, bool with_limit) {
  auto depot = inst.locs.slice(1, 0, 1);
  if (with_limit) depot = torch::cat({depot, finite_or_zero(inst.route_limit).view({-1, 1, 1})}, 2);
  const auto nodes = torch::cat({customers(inst.linehaul), customers(inst.backhaul), customers(inst.tw_start),
                                 customers(inst.tw_end), customers(inst.service), inst.locs.slice(1, 1)},
                                2);
  return {depot, nodes};
}

at::Tensor cada_prompt_flags(const Instance& inst) {
  return torch::cat({1 - flag(inst.open), flag(inst.open), flag(inst.has_tw), flag(inst.has_limit), flag(inst.has_backhaul)}, 1);
}

}  // namespace nco::model
