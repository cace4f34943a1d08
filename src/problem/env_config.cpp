#include "problem/env_config.h"

#include "core/error.h"
#include "core/strings.h"

namespace nco {

void add_env_keys(ConfigSchema& schema) {
  schema.add({"env.protocol", ValueType::String, "mvmoe",
              "problem protocol: mvmoe (16 variants, MTPOMO/MVMoE/ReLD) or routefinder (24 variants incl. MB)",
              {"mvmoe", "routefinder"}});
  schema.add({"env.size", ValueType::Int, "50", "customers per instance (N)"});
  schema.add({"env.variants", ValueType::StringList, "[CVRP]",
              "VRP variants, e.g. [CVRP, OVRP, VRPB, VRPL, VRPTW, OVRPTW]; 'all' = every variant of the protocol"});
  schema.add({"env.capacity", ValueType::Int, "0", "vehicle capacity in demand units; 0 = the protocol's for env.size"});
  schema.add({"env.pomo_size", ValueType::Int, "0",
              "POMO trajectories per instance; 0 = the protocol's (N, or 0.8 N for mvmoe backhaul variants)"});
  schema.add({"env.duration_limit_cap", ValueType::Float, "2.8",
              "routefinder generator: duration limits are drawn from U(2 D, max(cap, 2 D)); the official code uses 2.8, "
              "the seed paper writes 3"});
}

std::vector<Variant> read_variant_list(const Config& config, const std::string& key, Protocol protocol) {
  std::vector<Variant> out;
  const auto names = config.get_strings(key);
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (to_lower(names[i]) == "all") {
      for (const auto& v : protocol_variants(protocol)) out.push_back(v);
      continue;
    }
    try {
      const Variant v = Variant::parse(names[i]);
      require_variant_in(v, protocol);
      out.push_back(v);
    } catch (const ConfigError& e) {
      throw ConfigError(config.origin(key) + ": key '" + key + "' entry " + std::to_string(i) + ": " + e.what());
    }
  }
  return out;
}

EnvConfig read_env_config(const Config& config) {
  EnvConfig env;
  env.protocol = parse_protocol(config.get_string("env.protocol"));
  env.size = config.get_int_at_least("env.size", 1);
  env.capacity = config.get_int_at_least("env.capacity", 0);
  if (env.capacity == 0 && env.protocol == Protocol::Mvmoe) {
    try {
      (void)mvmoe::capacity_for(env.size);
    } catch (const ConfigError& e) {
      throw ConfigError(config.origin("env.size") + ": key 'env.size': " + e.what());
    }
  }
  env.pomo_size = config.get_int("env.pomo_size");
  if (env.pomo_size < 0 || env.pomo_size > env.size) {
    throw ConfigError(config.origin("env.pomo_size") + ": key 'env.pomo_size': must be between 0 and env.size");
  }
  env.duration_limit_cap = config.get_float("env.duration_limit_cap");
  if (!(env.duration_limit_cap > 0)) {
    throw ConfigError(config.origin("env.duration_limit_cap") + ": key 'env.duration_limit_cap': must be positive");
  }
  env.variants = read_variant_list(config, "env.variants", env.protocol);
  if (env.variants.empty()) throw ConfigError(config.origin("env.variants") + ": key 'env.variants': needs at least one variant");
  return env;
}

}  // namespace nco
