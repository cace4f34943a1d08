// Reading the golden files of the official RL4CO-based codes (../shared/golden/routefinder,
// ../shared/golden/cada): their JSON conventions and their instances as ours.
#pragma once

#include <catch2/catch.hpp>

#include <fstream>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "envs/instance.h"

namespace nco::test {

using json = nlohmann::json;

inline json read_json(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  return json::parse(in);
}

// Golden floats are the shortest decimals of float32 values; infinities are strings.
inline float as_float(const json& v) {
  if (v.is_string()) {
    const auto s = v.get<std::string>();
    if (s == "inf") return std::numeric_limits<float>::infinity();
    if (s == "-inf") return -std::numeric_limits<float>::infinity();
    return std::numeric_limits<float>::quiet_NaN();
  }
  return static_cast<float>(v.get<double>());
}

// The official generator's output as our instance: demands are already fractions of the unit
// capacity (capacity 1), the flags come from the variant name. RouteFinder's files list the
// customers' demands, CaDA's the depot's 0 too.
inline Instance golden_instance(const json& file) {
  const json& raw = file["instance"];
  const int64_t num = static_cast<int64_t>(raw["locs"].size());
  const int64_t n = static_cast<int64_t>(raw["locs"][0].size()) - 1;
  const bool depot_listed = static_cast<int64_t>(raw["demand_linehaul"][0].size()) == n + 1;
  InstanceSet set = InstanceSet::neutral(Protocol::RouteFinder, num, n);
  set.source = file["variant"].get<std::string>() + " golden";
  const Variant variant = Variant::parse(file["variant"].get<std::string>());
  for (int64_t i = 0; i < num; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    set.variants[ui] = variant;
    set.capacity[ui] = as_float(raw["vehicle_capacity"][ui][0]);
    set.route_limit[ui] = as_float(raw["distance_limit"][ui][0]);
    for (int64_t j = 0; j <= n; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      const auto node = set.node_index(i, j);
      set.locs[2 * node] = as_float(raw["locs"][ui][uj][0]);
      set.locs[2 * node + 1] = as_float(raw["locs"][ui][uj][1]);
      set.tw_start[node] = as_float(raw["time_windows"][ui][uj][0]);
      set.tw_end[node] = as_float(raw["time_windows"][ui][uj][1]);
      set.service[node] = as_float(raw["service_time"][ui][uj]);
      if (j > 0) {
        const auto at = depot_listed ? uj : uj - 1;
        set.linehaul[node] = as_float(raw["demand_linehaul"][ui][at]);
        set.backhaul[node] = as_float(raw["demand_backhaul"][ui][at]);
      }
    }
  }
  set.validate();
  return Instance::from_set(set);
}

}  // namespace nco::test
