// Solomon VRPTW benchmark instances (.txt), read as stored (no scaling).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace nco::io {

struct SolomonNode {
  double x = 0, y = 0, demand = 0, ready = 0, due = 0, service = 0;
};

struct SolomonInstance {
  std::string name;
  int vehicles = 0;
  double capacity = 0;
  std::vector<SolomonNode> nodes;  ///< node 0 is the depot
};

/// Throws DataError naming `context` and the line at fault.
SolomonInstance parse_solomon(std::string_view text, const std::string& context);

}  // namespace nco::io
