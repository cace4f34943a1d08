// Generated instance sets for the solver's tests: every variant of both protocols, each set both
// as the env's batch (to replay tours through the env) and as the solver's host arrays.
#pragma once

#include <torch/types.h>

#include <string>
#include <utility>
#include <vector>

#include "envs/checker.h"
#include "envs/env.h"
#include "envs/generator.h"
#include "solver/problem.h"

namespace nco::test {

/// Every variant of both protocols: the 16 under MVMoE's rules, the 24 under RouteFinder's.
inline std::vector<std::pair<Protocol, Variant>> all_variants() {
  std::vector<std::pair<Protocol, Variant>> out;
  for (const Protocol p : {Protocol::Mvmoe, Protocol::RouteFinder}) {
    for (const Variant& v : protocol_variants(p)) out.emplace_back(p, v);
  }
  return out;
}

inline std::string label(Protocol p, const Variant& v) { return protocol_name(p) + " " + v.name(); }

/// Generated instances as both the env's batch and the solver's host arrays (capacity 1, the
/// demands already divided, so both sides hold the same float32 fractions).
struct Generated {
  Instance batch;
  InstanceSet set;
};

inline Generated generate_set(Protocol p, const Variant& v, int64_t size, int64_t num, uint64_t seed, int64_t capacity) {
  GeneratorOptions options;
  options.protocol = p;
  options.size = size;
  options.capacity = capacity;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  Generated g;
  g.batch = generate(options, v, num, gen);
  g.set = g.batch.to_set(Instance::DemandUnits::Normalised);
  g.set.source = "generated " + label(p, v);
  return g;
}

/// RouteFinder VRPTW with two customers 0.2 apart, each 1 from the depot (open till 100), both
/// opening at 1 and closing at `end_1` / `end_2`, no service, each delivering `demand`: the
/// smallest instance on which one shared route is late (after 1 the vehicle reaches 2 at 1.2),
/// so that the search's price of time warp decides between one route and two.
inline solver::Problem two_windowed_customers(float end_1, float end_2, float demand) {
  const auto g = generate_set(Protocol::RouteFinder, Variant::parse("VRPTW"), 2, 1, 31, 30);
  solver::Problem problem = solver::Problem::from_set(g.set, 0);
  const float legs[3][3] = {{0.0f, 1.0f, 1.0f}, {1.0f, 0.0f, 0.2f}, {1.0f, 0.2f, 0.0f}};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) problem.dist[static_cast<std::size_t>(3 * i + j)] = legs[i][j];
  }
  problem.tw_start = {0.0f, 1.0f, 1.0f};
  problem.tw_end = {100.0f, end_1, end_2};
  problem.service = {0.0f, 0.0f, 0.0f};
  problem.linehaul[1] = problem.linehaul[2] = demand;
  return problem;
}

inline std::vector<CheckRecord> replay(const Instance& batch, const std::vector<std::vector<int>>& tours) {
  SolutionSet sols;
  sols.source = "test tours";
  for (const auto& t : tours) {
    sols.tours.emplace_back(t.begin(), t.end());
    sols.costs.push_back(0.0);
  }
  return check_solutions(batch, sols);
}

}  // namespace nco::test
