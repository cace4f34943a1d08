// Benchmark instance files the evaluator reads besides the official .pkl/.npz test sets, turned
// into InstanceSets the way the official testers normalise them (docs/PROTOCOLS.md §2.7):
//  * CVRPLib .vrp (+ .sol): coordinates / 1000; tour costs in file units are env costs x 1000
//    with every segment rounded to an integer (the rounding of the best-known solutions);
//  * Solomon .txt: everything (coordinates, windows, service) divided by
//    scaler = max(max coordinate, depot due date / 3), so the depot closes at <= 3 as in the
//    MVMoE training data; costs again x scaler with per-segment rounding (MVMoE's loc_scaler);
//  * ReLD's LKH text sets (vrpN_test_lkh.txt): one CVRP instance per line, with its LKH tour.
#pragma once

#include <optional>
#include <string>

#include "problem/instance_set.h"
#include "problem/solutions.h"

namespace nco {

/// Instances plus how their env costs map to the file's units.
struct BenchmarkSet {
  InstanceSet instances;
  /// Cost in the file's units = env cost x cost_scale.
  double cost_scale = 1.0;
  /// > 0: the env rounds each segment as round(len x s) / s (EnvOptions::cost_rounding_scale).
  double cost_rounding_scale = 0.0;
  /// Reference tours/costs found with the instances (.sol next to a .vrp, the LKH tour of a
  /// text line), in the file's units.
  std::optional<SolutionSet> references;
};

/// A CVRPLib .vrp file; `solution` (a .sol path, may be empty) gives its best-known solution.
BenchmarkSet read_cvrplib(const std::string& path, const std::string& solution, Protocol protocol);

/// A Solomon VRPTW .txt file; `solution` (a VRPLIB-style .sol with a 'Cost' line, may be empty).
BenchmarkSet read_solomon(const std::string& path, const std::string& solution, Protocol protocol);

/// ReLD's LKH text layout (one instance per line, the LKH tour and cost included).
BenchmarkSet read_lkh_text(const std::string& path, Protocol protocol);

/// True if the .txt file at `path` is in the LKH text layout (its first token is "depot").
bool is_lkh_text(const std::string& path);

}  // namespace nco
