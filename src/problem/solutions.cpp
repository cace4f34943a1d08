#include "problem/solutions.h"

#include "core/error.h"

namespace nco {

SolutionSet SolutionSet::slice(int64_t offset, int64_t count) const {
  if (offset < 0 || offset > num()) {
    throw DataError(source + ": offset " + std::to_string(offset) + " is outside the " + std::to_string(num()) +
                    " solutions of the file");
  }
  if (count < 0) count = num() - offset;
  if (offset + count > num()) {
    throw DataError(source + ": solutions " + std::to_string(offset) + ".." + std::to_string(offset + count - 1) +
                    " requested, the file has " + std::to_string(num()));
  }
  SolutionSet out;
  out.source = source;
  out.costs.assign(costs.begin() + offset, costs.begin() + offset + count);
  out.tours.assign(tours.begin() + offset, tours.begin() + offset + count);
  return out;
}

std::vector<int64_t> canonical_tour(const std::vector<int64_t>& raw) {
  std::vector<int64_t> out;
  for (int64_t node : raw) {
    if (node == 0 && (out.empty() || out.back() == 0)) continue;
    out.push_back(node);
  }
  while (!out.empty() && out.back() == 0) out.pop_back();
  return out;
}

}  // namespace nco
