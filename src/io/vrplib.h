// CVRPLib (VRPLIB / TSPLIB-style) .vrp instances and .sol solutions, read as stored (no scaling).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace nco::io {

struct VrplibInstance {
  std::string name;
  std::string edge_weight_type;                ///< only EUC_2D is accepted
  double capacity = 0.0;
  std::vector<std::array<double, 2>> coords;   ///< depot first, then customers in file order
  std::vector<double> demands;                 ///< same order; depot demand (0) first
  std::optional<double> distance_limit;        ///< DISTANCE key, if present
  std::optional<double> service_time;          ///< SERVICE_TIME key, if present
  int64_t num_customers() const { return static_cast<int64_t>(coords.size()) - 1; }
};

/// Routes of customer indices 1..N (positions in the depot-first order) and the stated cost.
struct VrplibSolution {
  std::vector<std::vector<int64_t>> routes;
  std::optional<double> cost;
};

/// Throws DataError naming `context` and the line at fault.
VrplibInstance parse_vrplib(std::string_view text, const std::string& context);
VrplibSolution parse_vrplib_solution(std::string_view text, const std::string& context);
/// The CVRPLib .sol layout parse_vrplib_solution reads: "Route #k: ids..." lines, then "Cost C".
std::string write_vrplib_solution(const VrplibSolution& solution);

}  // namespace nco::io
