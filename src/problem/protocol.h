// The two problem protocols and their constants. A protocol fixes the generator distributions
// and the step rules; variants (variant.h) then switch constraints on and off within it.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace nco {

enum class Protocol {
  Mvmoe,        ///< Routing-MVMoE / MTPOMO / ReLD: signed demand, freely mixing backhauls, L = 3, TW on [0, 3]
  RouteFinder,  ///< RouteFinder / CaDA: separate pickups, B precedence or MB mixing, sampled L, TW on [0, 4.6]
};

/// "mvmoe" / "routefinder". Throws ConfigError (with the nearest name) on anything else.
Protocol parse_protocol(std::string_view name);
std::string protocol_name(Protocol p);

namespace mvmoe {
constexpr double kEps = 1e-5;              ///< tolerance of every feasibility comparison
constexpr float kDepotEnd = 3.0f;          ///< time windows live on [0, 3]
constexpr float kServiceTime = 0.2f;
constexpr float kRouteLimit = 3.0f;
constexpr double kBackhaulRatio = 0.2;     ///< exactly floor(0.2 N) backhaul customers
/// Vehicle capacity of the official generator: N=20 -> 30, 50 -> 40, 100 -> 50, 200 -> 70.
/// Throws ConfigError for any other N (pass an explicit capacity instead).
int64_t capacity_for(int64_t num_customers);
/// POMO starts of backhaul instances: min(int(0.8 N), pomo), the first linehaul customers.
int64_t backhaul_pomo_size(int64_t num_customers);
}  // namespace mvmoe

namespace routefinder {
constexpr float kMaxTime = 4.6f;           ///< depot window end
constexpr double kBackhaulProbability = 0.2;
constexpr double kLimitCap = 2.8;          ///< upper end of the sampled duration limit
constexpr float kUnboundedRemaining = 10.0f;  ///< RF context: remaining distance when there is no limit
/// 30 for N <= 20, 30 + floor(N/5) up to N = 1000, 230 + floor((N - 1000)/33.3) above.
int64_t capacity_for(int64_t num_customers);
}  // namespace routefinder

}  // namespace nco
