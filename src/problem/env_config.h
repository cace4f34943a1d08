// The `env.*` section of a run configuration: which protocol, size and variants a run uses.
#pragma once

#include <cstdint>
#include <vector>

#include "core/config.h"
#include "problem/variant.h"

namespace nco {

struct EnvConfig {
  Protocol protocol = Protocol::Mvmoe;
  int64_t size = 50;
  std::vector<Variant> variants;
  int64_t capacity = 0;   ///< 0: the protocol's capacity for `size`
  int64_t pomo_size = 0;  ///< 0: the protocol's POMO size
  double duration_limit_cap = 2.8;  ///< routefinder generator: upper end of the sampled duration limit
};

/// Declares the env.* keys (with their defaults and help) in `schema`.
void add_env_keys(ConfigSchema& schema);

/// Variant names ("all" = every variant of the protocol) as variants; errors name `key` and its origin.
std::vector<Variant> read_variant_list(const Config& config, const std::string& key, Protocol protocol);

/// Reads and checks the env.* keys; errors name the key and where its value came from.
EnvConfig read_env_config(const Config& config);

}  // namespace nco
