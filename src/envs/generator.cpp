#include "envs/generator.h"

#include <torch/types.h>

#include "core/error.h"

namespace nco {

namespace {

torch::Tensor flags_of(const std::vector<Variant>& variants, bool Variant::*flag) {
  std::vector<uint8_t> bits;
  for (const auto& v : variants) bits.push_back(v.*flag ? 1 : 0);
  return torch::tensor(bits, torch::kUInt8).to(torch::kBool);
}

// Sets the neutral values for every attribute an instance's variant lacks.
void remove_absent_attributes(Instance& inst) {
  const auto no_tw = ~inst.has_tw.unsqueeze(1);
  inst.tw_start = inst.tw_start.masked_fill(no_tw, 0.0);
  inst.tw_end = inst.tw_end.masked_fill(no_tw, std::numeric_limits<float>::infinity());
  inst.service = inst.service.masked_fill(no_tw, 0.0);
  inst.route_limit = inst.route_limit.masked_fill(~inst.has_limit, std::numeric_limits<float>::infinity());
  // Without backhauls, a would-be pickup customer delivers the same amount instead.
  const auto no_b = ~inst.has_backhaul.unsqueeze(1);
  inst.linehaul = torch::where(no_b, inst.linehaul + inst.backhaul, inst.linehaul);
  inst.backhaul = inst.backhaul.masked_fill(no_b, 0.0);
}

torch::Tensor depot_distances(const torch::Tensor& locs) {
  // [B, N] distance of every customer from the depot, as the official code computes it.
  return (locs.slice(1, 1) - locs.slice(1, 0, 1)).norm(2, -1);
}

Instance generate_mvmoe(int64_t n, int64_t capacity, const std::vector<Variant>& variants, at::Generator& gen) {
  const auto b = static_cast<int64_t>(variants.size());
  const auto has_tw = flags_of(variants, &Variant::tw);
  const bool any_tw = has_tw.any().item<bool>();
  Instance inst;
  for (int attempt = 0;; ++attempt) {
    if (attempt == 1000) throw Error("mvmoe generator: no valid time windows after 1000 attempts");
    const auto depot = torch::rand({b, 1, 2}, gen);
    const auto nodes = torch::rand({b, n, 2}, gen);
    inst.locs = torch::cat({depot, nodes}, 1);
    const float depot_end = mvmoe::kDepotEnd, svc = mvmoe::kServiceTime;
    // Window centre uniform on [t0j, depot_end - t0j - service], half-width uniform on (service/2, depot_end/3].
    const auto t0 = (nodes - depot).norm(2, -1);
    const auto lo = t0, hi = depot_end - t0 - svc;
    const auto centre = (lo - hi) * torch::rand({b, n}, gen) + hi;
    const double max_half = depot_end / 3.0, min_half = svc / 2.0;
    const auto half = (min_half - max_half) * torch::rand({b, n}, gen) + max_half;
    const auto start = torch::clamp(centre - half, 0.0, depot_end);
    const auto end = torch::clamp(centre + half, 0.0, depot_end);
    if (any_tw) {
      // The official batch is redrawn whenever a customer cannot be served and the vehicle be back by depot_end.
      const auto late = (torch::max(t0, start) + svc + t0) > depot_end + mvmoe::kEps;
      if ((late & has_tw.unsqueeze(1)).any().item<bool>()) continue;
    }
    const auto zero = torch::zeros({b, 1});
    inst.tw_start = torch::cat({zero, start}, 1);
    inst.tw_end = torch::cat({zero + depot_end, end}, 1);
    inst.service = torch::cat({zero, torch::full({b, n}, svc)}, 1);
    break;
  }
  const auto cap = static_cast<double>(capacity);
  const auto demand = torch::randint(1, 10, {b, n}, gen, torch::kFloat32) / cap;
  // One set of floor(0.2 N) backhaul customers for the whole batch (randperm, as the official code).
  const auto num_backhaul = static_cast<int64_t>(std::floor(mvmoe::kBackhaulRatio * static_cast<double>(n)));
  const auto chosen = torch::randperm(n, gen).slice(0, 0, num_backhaul);
  auto is_pickup = torch::zeros({b, n}, torch::kBool);
  is_pickup.index_fill_(1, chosen, true);
  const auto zero = torch::zeros({b, 1});
  inst.linehaul = torch::cat({zero, demand.masked_fill(is_pickup, 0.0)}, 1);
  inst.backhaul = torch::cat({zero, demand.masked_fill(~is_pickup, 0.0)}, 1);
  inst.route_limit = torch::full({b}, mvmoe::kRouteLimit);
  return inst;
}

Instance generate_routefinder(int64_t n, int64_t capacity, int64_t b, double limit_cap, at::Generator& gen) {
  Instance inst;
  inst.locs = torch::rand({b, n + 1, 2}, gen);
  const auto cap = static_cast<double>(capacity);
  const auto delivery = torch::randint(1, 10, {b, n}, gen, torch::kFloat32);
  const auto pickup = torch::randint(1, 10, {b, n}, gen, torch::kFloat32);
  const auto is_pickup = torch::rand({b, n}, gen) < routefinder::kBackhaulProbability;
  const auto zero = torch::zeros({b, 1});
  inst.linehaul = torch::cat({zero, delivery.masked_fill(is_pickup, 0.0) / cap}, 1);
  inst.backhaul = torch::cat({zero, pickup.masked_fill(~is_pickup, 0.0) / cap}, 1);
  // Service s ~ U(0.15, 0.18), window length w ~ U(0.18, 0.20), start e ~ U(d0, T - s - w - d0):
  // leaving the depot at 0 always reaches a customer before its window opens and returns by T.
  const double horizon = routefinder::kMaxTime;
  const auto d0 = depot_distances(inst.locs);
  const auto service = 0.15 + 0.03 * torch::rand({b, n}, gen);
  const auto length = 0.18 + 0.02 * torch::rand({b, n}, gen);
  const auto start = d0 + torch::rand({b, n}, gen) * (horizon - service - length - 2 * d0);
  inst.tw_start = torch::cat({zero, start}, 1);
  inst.tw_end = torch::cat({zero + horizon, start + length}, 1);
  inst.service = torch::cat({zero, service}, 1);
  // Duration limit ~ U(2 D + 1e-6, max(cap, 2 D + 2e-6)) with D the farthest customer.
  const auto reach = 2 * std::get<0>(d0.max(1));
  const auto lower = reach + 1e-6;
  const auto upper = torch::clamp_min(reach + 2e-6, limit_cap);
  inst.route_limit = lower + torch::rand({b}, gen) * (upper - lower);
  return inst;
}

}  // namespace

int64_t generator_capacity(const GeneratorOptions& options) {
  if (options.capacity > 0) return options.capacity;
  return options.protocol == Protocol::Mvmoe ? mvmoe::capacity_for(options.size)
                                             : routefinder::capacity_for(options.size);
}

Instance generate(const GeneratorOptions& options, const std::vector<Variant>& variants, at::Generator& gen) {
  if (variants.empty()) throw ConfigError("generator: empty batch");
  if (options.size < 1) throw ConfigError("generator: instances need at least one customer");
  for (const auto& v : variants) require_variant_in(v, options.protocol);
  const int64_t capacity = generator_capacity(options);
  if (capacity < 9) throw ConfigError("generator: capacity " + std::to_string(capacity) + " is below the largest demand (9)");
  Instance inst = options.protocol == Protocol::Mvmoe
                      ? generate_mvmoe(options.size, capacity, variants, gen)
                      : generate_routefinder(options.size, capacity, static_cast<int64_t>(variants.size()),
                                             options.duration_limit_cap, gen);
  inst.protocol = options.protocol;
  inst.source = "generated (" + protocol_name(options.protocol) + ", N=" + std::to_string(options.size) + ")";
  inst.capacity = torch::full({static_cast<int64_t>(variants.size())}, static_cast<float>(capacity));
  inst.open = flags_of(variants, &Variant::open);
  inst.has_backhaul = flags_of(variants, &Variant::backhaul);
  inst.mixed = flags_of(variants, &Variant::mixed);
  inst.has_limit = flags_of(variants, &Variant::limit);
  inst.has_tw = flags_of(variants, &Variant::tw);
  remove_absent_attributes(inst);
  return inst;
}

Instance generate(const GeneratorOptions& options, const Variant& variant, int64_t batch, at::Generator& gen) {
  return generate(options, std::vector<Variant>(static_cast<std::size_t>(batch), variant), gen);
}

std::vector<Variant> sample_variants(const std::vector<Variant>& pool, int64_t batch, at::Generator& gen) {
  if (pool.empty()) throw ConfigError("generator: no variants to sample from");
  const auto picks = torch::randint(static_cast<int64_t>(pool.size()), {batch}, gen, torch::kLong);
  std::vector<Variant> out;
  out.reserve(static_cast<std::size_t>(batch));
  const auto* p = picks.data_ptr<int64_t>();
  for (int64_t i = 0; i < batch; ++i) out.push_back(pool[static_cast<std::size_t>(p[i])]);
  return out;
}

}  // namespace nco
