#include "problem/protocol.h"

#include <cmath>

#include "core/error.h"
#include "core/strings.h"

namespace nco {

Protocol parse_protocol(std::string_view name) {
  const std::string n = to_lower(name);
  if (n == "mvmoe") return Protocol::Mvmoe;
  if (n == "routefinder" || n == "rf") return Protocol::RouteFinder;
  throw ConfigError("unknown protocol '" + std::string(name) + "': expected mvmoe or routefinder" +
                    did_you_mean(n, {"mvmoe", "routefinder"}));
}

std::string protocol_name(Protocol p) { return p == Protocol::Mvmoe ? "mvmoe" : "routefinder"; }

int64_t mvmoe::capacity_for(int64_t n) {
  switch (n) {
    case 20: return 30;
    case 50: return 40;
    case 100: return 50;
    case 200: return 70;
    default:
      throw ConfigError("the mvmoe protocol defines the capacity only for N = 20, 50, 100, 200 (got N = " +
                        std::to_string(n) + "); set env.capacity explicitly");
  }
}

int64_t mvmoe::backhaul_pomo_size(int64_t n) {
  // Python's int(N * 0.8), reproduced in double arithmetic so that every N agrees.
  return static_cast<int64_t>(static_cast<double>(n) * 0.8);
}

int64_t routefinder::capacity_for(int64_t n) {
  if (n <= 20) return 30;
  if (n <= 1000) return 30 + n / 5;
  return 230 + static_cast<int64_t>(std::floor(static_cast<double>(n - 1000) / 33.3));
}

}  // namespace nco
