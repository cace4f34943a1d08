// One VRP instance as the classical solver sees it: host arrays for a single instance, with the
// pairwise distances in float32 computed by the environment's own expression, so the solver's
// feasibility judge (route_rules.h) compares exactly the numbers the environment compares.
// Torch-free.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "problem/instance_set.h"

namespace nco::solver {

struct Problem {
  Protocol protocol = Protocol::Mvmoe;
  Variant variant;
  int n = 0;                      ///< customers; nodes are 0 (depot) .. n
  std::vector<float> dist;        ///< [(n+1) * (n+1)] row-major, float32 as the env computes them
  std::vector<float> x, y;        ///< [n+1] coordinates (only geometry: polar angles around the depot)
  std::vector<float> linehaul;    ///< [n+1] deliveries as fractions of the capacity (float32 division, as the env)
  std::vector<float> backhaul;    ///< [n+1] pickups, likewise
  std::vector<float> demand;      ///< [n+1] MVMoE's signed demand linehaul - backhaul (float32)
  std::vector<float> tw_start, tw_end, service;  ///< [n+1]; neutral [0, inf], 0 without TW
  float route_limit = kInf;       ///< +inf without L
  /// What a leg costs, where that differs from its length: benchmark sets whose costs round every
  /// edge (CVRPLib: round(length x 1000) / 1000, as the env does with cost_rounding_scale). Empty:
  /// a leg costs its length. The rules always see the unrounded lengths, as the env's do.
  std::vector<float> leg_cost;
  std::string label;              ///< "FILE: instance I", for error messages

  int nodes() const { return n + 1; }
  float d(int from, int to) const { return dist[static_cast<std::size_t>(from) * static_cast<std::size_t>(n + 1) + to]; }
  float leg(int from, int to) const {
    return leg_cost.empty() ? d(from, to) : leg_cost[static_cast<std::size_t>(from) * static_cast<std::size_t>(n + 1) + to];
  }
  bool is_pickup(int node) const { return backhaul[static_cast<std::size_t>(node)] > 0; }

  /// Instance `index` of `set`. The distance of nodes i, j is sqrt(fma(dy, dy, dx * dx)) in
  /// float32 with dx = x_i - x_j: the value torch's 2-norm over the coordinate pair gives (on
  /// CPUs with FMA, which ATen's vectorised reduction then uses). Solutions are still replayed
  /// through the env before anything is written, so a difference could never go unnoticed.
  /// With `cost_rounding_scale` > 0, legs cost as the env rounds them: its segment length
  /// sqrt(dx*dx + dy*dy), then round(length x scale) / scale, all in float32.
  static Problem from_set(const InstanceSet& set, int64_t index, double cost_rounding_scale = 0.0);
};

}  // namespace nco::solver
