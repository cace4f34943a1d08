// Reference solutions (tours and their stored costs), normalised to one encoding.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace nco {

struct SolutionSet {
  /// Tour lengths as the solver stored them, made positive (RouteFinder stores them negated).
  std::vector<double> costs;
  /// Customers 1..N of all routes, a single 0 between routes, no leading or trailing 0
  /// (the MVMoE encoding; RouteFinder's depot-led, zero-padded action rows are converted).
  std::vector<std::vector<int64_t>> tours;
  std::string source;

  int64_t num() const { return static_cast<int64_t>(tours.size()); }
  /// Solutions [offset, offset + count) (count < 0: to the end). Throws DataError if out of range.
  SolutionSet slice(int64_t offset, int64_t count) const;
};

/// Drops leading/trailing depot visits and collapses repeated ones: [0,3,0,0,5,0] -> [3,0,5].
std::vector<int64_t> canonical_tour(const std::vector<int64_t>& raw);

}  // namespace nco
