#include "solver/hgs_split.h"

#include <limits>

namespace nco::solver {

void split(const HgsData& data, HgsIndividual& individual, double penalty) {
  const std::vector<int>& giant = individual.giant;
  const int n = static_cast<int>(giant.size());
  // best[j]: cheapest cutting of the first j customers; cut[j]: where its last route starts.
  std::vector<double> best(static_cast<std::size_t>(n) + 1, std::numeric_limits<double>::infinity());
  std::vector<int> cut(static_cast<std::size_t>(n) + 1, 0);
  best[0] = 0.0;
  for (int i = 0; i < n; ++i) {
    double load = 0.0, length = 0.0;
    for (int j = i; j < n; ++j) {
      const int c = giant[static_cast<std::size_t>(j)];
      load += data.demand[static_cast<std::size_t>(c)];
      if (load > 1.5 && j > i) break;
      length += j == i ? data.leg(0, c) : data.leg(giant[static_cast<std::size_t>(j - 1)], c);
      const double cost = best[static_cast<std::size_t>(i)] + length + data.leg(c, 0) + penalty * HgsData::excess(load);
      if (cost < best[static_cast<std::size_t>(j) + 1]) {
        best[static_cast<std::size_t>(j) + 1] = cost;
        cut[static_cast<std::size_t>(j) + 1] = i;
      }
    }
  }
  individual.routes.clear();
  for (int j = n; j > 0; j = cut[static_cast<std::size_t>(j)]) {
    individual.routes.emplace_back(giant.begin() + cut[static_cast<std::size_t>(j)], giant.begin() + j);
  }
  individual.evaluate(data, penalty);
}

}  // namespace nco::solver
