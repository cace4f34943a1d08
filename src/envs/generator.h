// Seeded instance generators with the training distributions of the two protocols
// (docs/PROTOCOLS.md §2.2, §3.1). All randomness comes from the given
// torch generator, so a seed fixes the instances.
#pragma once

#include <cstdint>
#include <vector>

#include <ATen/core/Generator.h>

#include "envs/instance.h"

namespace nco {

struct GeneratorOptions {
  Protocol protocol = Protocol::Mvmoe;
  int64_t size = 50;      ///< customers per instance
  int64_t capacity = 0;   ///< vehicle capacity in demand units; 0: the protocol's value for `size`
  /// RouteFinder: the duration limit is drawn from U(2 D, max(cap, 2 D)), D the farthest customer.
  /// Every official code path uses 2.8; the seed paper writes 3 (a conflict: docs/PROTOCOLS.md §3.1).
  double duration_limit_cap = routefinder::kLimitCap;
};

/// One instance per entry of `variants` (a batch may mix variants). Instances are drawn with
/// every attribute and the attributes a variant lacks are then removed, as RouteFinder does;
/// under the mvmoe protocol the backhaul customers are one random set shared by the batch, as
/// in the official generator.
Instance generate(const GeneratorOptions& options, const std::vector<Variant>& variants, at::Generator& gen);

/// `batch` instances of one variant.
Instance generate(const GeneratorOptions& options, const Variant& variant, int64_t batch, at::Generator& gen);

/// `batch` draws, each uniform over `pool` (RouteFinder's mixed-batch training over its 16
/// variants is exactly this: every constraint kept with probability 1/2, per instance).
std::vector<Variant> sample_variants(const std::vector<Variant>& pool, int64_t batch, at::Generator& gen);

/// The vehicle capacity `options` implies.
int64_t generator_capacity(const GeneratorOptions& options);

}  // namespace nco
