// What the search tests share: seeded tiny models, generated instances, and the replay of a
// search's tours through the checker.
#pragma once

#include <catch2/catch.hpp>

#include <ATen/CPUGeneratorImpl.h>
#include <torch/types.h>

#include "envs/checker.h"
#include "envs/generator.h"
#include "models/model.h"
#include "search/search_outcome.h"

namespace nco::test {

inline std::shared_ptr<model::RoutingModelImpl> seeded_model(const model::ModelConfig& c, uint64_t seed = 1) {
  torch::manual_seed(seed);
  auto m = model::build_model(c);
  m->eval();
  return m;
}

inline Instance generated(Protocol protocol, const char* variant, int64_t batch = 3, int64_t n = 20) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(21);
  return generate({protocol, n, 0}, Variant::parse(variant), batch, gen);
}

/// Each row's returned tour is feasible under the env's rules and costs what the search says.
inline void check_tours_replay(const Instance& inst, const search::SearchOutcome& out) {
  SolutionSet sols;
  for (int64_t i = 0; i < inst.batch(); ++i) {
    const auto row = out.actions[i].contiguous();
    sols.tours.push_back(canonical_tour(std::vector<int64_t>(row.data_ptr<int64_t>(), row.data_ptr<int64_t>() + row.numel())));
    sols.costs.push_back(out.cost[i].item<double>());
  }
  for (const auto& rec : check_solutions(inst, sols)) {
    CHECK(rec.feasible);
    CHECK(rec.cost == Approx(rec.reference).epsilon(1e-5));
  }
}

}  // namespace nco::test
