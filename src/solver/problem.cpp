#include "solver/problem.h"

#include <cmath>

#include "core/error.h"

namespace nco::solver {

Problem Problem::from_set(const InstanceSet& set, int64_t index, double cost_rounding_scale) {
  if (index < 0 || index >= set.num) {
    throw Error(set.source + ": instance " + std::to_string(index) + " out of range (" + std::to_string(set.num) + " instances)");
  }
  Problem p;
  p.protocol = set.protocol;
  p.variant = set.variants[static_cast<std::size_t>(index)];
  p.n = static_cast<int>(set.size);
  p.label = set.source + ": instance " + std::to_string(index);
  const int n1 = p.nodes();
  const float capacity = set.capacity[static_cast<std::size_t>(index)];
  p.linehaul.resize(n1);
  p.backhaul.resize(n1);
  p.demand.resize(n1);
  p.tw_start.resize(n1);
  p.tw_end.resize(n1);
  p.service.resize(n1);
  for (int i = 0; i < n1; ++i) {
    const std::size_t k = set.node_index(index, i);
    p.linehaul[i] = set.linehaul[k] / capacity;
    p.backhaul[i] = set.backhaul[k] / capacity;
    p.demand[i] = p.linehaul[i] - p.backhaul[i];
    p.tw_start[i] = set.tw_start[k];
    p.tw_end[i] = set.tw_end[k];
    p.service[i] = set.service[k];
  }
  p.route_limit = set.route_limit[static_cast<std::size_t>(index)];
  p.dist.resize(static_cast<std::size_t>(n1) * n1);
  const float* xy = set.locs.data() + set.node_index(index, 0) * 2;
  p.x.resize(n1);
  p.y.resize(n1);
  for (int i = 0; i < n1; ++i) {
    p.x[i] = xy[2 * i];
    p.y[i] = xy[2 * i + 1];
  }
  for (int i = 0; i < n1; ++i) {
    for (int j = 0; j < n1; ++j) {
      const float dx = xy[2 * i] - xy[2 * j];
      const float dy = xy[2 * i + 1] - xy[2 * j + 1];
      p.dist[static_cast<std::size_t>(i) * n1 + j] = std::sqrt(std::fma(dy, dy, dx * dx));
    }
  }
  if (cost_rounding_scale > 0) {
    const auto scale = static_cast<float>(cost_rounding_scale);
    p.leg_cost.resize(p.dist.size());
    for (int i = 0; i < n1; ++i) {
      for (int j = 0; j < n1; ++j) {
        const float dx = xy[2 * i] - xy[2 * j];
        const float dy = xy[2 * i + 1] - xy[2 * j + 1];
        const float length = std::sqrt(dx * dx + dy * dy);
        p.leg_cost[static_cast<std::size_t>(i) * n1 + j] = std::nearbyint(length * scale) / scale;
      }
    }
  }
  return p;
}

}  // namespace nco::solver
