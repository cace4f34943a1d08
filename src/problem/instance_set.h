// A set of VRP instances of one size, held as plain host arrays: what the dataset readers
// produce and the writers consume. Torch-free, so the readers can be fuzzed and built quickly;
// `Instance` (instance.h) turns it into batched tensors.
//
// Every attribute is present for every instance, with neutral values where a variant lacks it
// (RouteFinder's convention): no TW -> window [0, +inf] and service 0; no L -> limit +inf;
// no B -> pickups 0. Which constraints an instance has is recorded in its Variant flags.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "problem/variant.h"

namespace nco {

struct InstanceSet {
  Protocol protocol = Protocol::Mvmoe;
  int64_t num = 0;    ///< number of instances
  int64_t size = 0;   ///< customers per instance (N); node 0 is the depot, so N+1 nodes
  std::vector<Variant> variants;   ///< [num]
  std::vector<float> locs;         ///< [num, N+1, 2]
  std::vector<float> linehaul;     ///< [num, N+1] deliveries as stored (depot 0); divided by capacity when used
  std::vector<float> backhaul;     ///< [num, N+1] pickups (positive) as stored
  std::vector<float> capacity;     ///< [num] vehicle capacity in the units of the demands
  std::vector<float> tw_start;     ///< [num, N+1] depot row = depot window
  std::vector<float> tw_end;       ///< [num, N+1]
  std::vector<float> service;      ///< [num, N+1] depot 0
  std::vector<float> route_limit;  ///< [num]
  std::string source;              ///< file the set came from, for error messages

  int64_t nodes() const { return size + 1; }
  std::size_t node_index(int64_t instance, int64_t node) const {
    return static_cast<std::size_t>(instance * nodes() + node);
  }

  /// An empty set of `num` instances of `size` customers with neutral attribute values.
  static InstanceSet neutral(Protocol protocol, int64_t num, int64_t size);

  /// Instances [offset, offset + count) (count < 0: to the end). Throws DataError if out of range.
  InstanceSet slice(int64_t offset, int64_t count) const;

  /// Structural checks: array sizes, finite coordinates, non-negative finite demands, positive
  /// capacity, ordered time windows, flags consistent with the data. Throws DataError naming the
  /// source, the record and the node. (Whether every customer can be served at all is checked
  /// by the environment's own rules: `check_servable` in env.h.)
  void validate() const;
};

constexpr float kInf = std::numeric_limits<float>::infinity();

}  // namespace nco
