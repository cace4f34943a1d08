// The generators draw from the protocols' distributions (docs/PROTOCOLS.md §2.2,
// §3.1): checked statistic by statistic on large batches.
#include <catch2/catch.hpp>

#include <torch/types.h>

#include "core/error.h"
#include "envs/env.h"
#include "envs/generator.h"

using namespace nco;

namespace {

torch::Tensor customers(const torch::Tensor& per_node) { return per_node.slice(1, 1); }

at::Generator seeded(uint64_t seed) { return at::make_generator<at::CPUGeneratorImpl>(seed); }

}  // namespace

TEST_CASE("mvmoe generator: demands, capacity and shared backhaul positions") {
  auto gen = seeded(1);
  const Instance inst = generate({Protocol::Mvmoe, 50, 0}, Variant::parse("VRPB"), 500, gen);
  CHECK(inst.capacity[0].item<float>() == 40.0f);
  const auto delivery = customers(inst.linehaul) * 40, pickup = customers(inst.backhaul) * 40;
  const auto demand = delivery + pickup;
  CHECK(torch::allclose(demand, demand.round(), 0, 1e-4));
  CHECK(demand.min().item<float>() == Approx(1));
  CHECK(demand.max().item<float>() == Approx(9));
  CHECK(((delivery > 0) ^ (pickup > 0)).all().item<bool>());  // each customer is one or the other
  const auto is_pickup = pickup > 0;
  CHECK((is_pickup.sum(1) == 10).all().item<bool>());         // exactly floor(0.2 N)
  CHECK(is_pickup.eq(is_pickup[0].unsqueeze(0)).all().item<bool>());  // same positions in the whole batch
  // Every demand value 1..9 occurs with about the same frequency (25 000 draws: 2778 each, sd 50).
  for (int k = 1; k <= 9; ++k) {
    const auto count = (demand.round() == k).sum().item<int64_t>();
    CHECK(count > 2500);
    CHECK(count < 3050);
  }
  CHECK(std::isinf(inst.route_limit[0].item<float>()));
  CHECK(torch::equal(inst.service, torch::zeros_like(inst.service)));
}

TEST_CASE("mvmoe generator: capacity per size, duration limit 3") {
  auto gen = seeded(2);
  for (auto [n, cap] : {std::pair<int64_t, float>{20, 30}, {50, 40}, {100, 50}, {200, 70}}) {
    const Instance inst = generate({Protocol::Mvmoe, n, 0}, Variant::parse("VRPL"), 4, gen);
    CHECK(inst.capacity[0].item<float>() == cap);
    CHECK(inst.route_limit.eq(3.0).all().item<bool>());
    CHECK_FALSE(inst.has_backhaul.any().item<bool>());
  }
  CHECK_THROWS_AS(generate({Protocol::Mvmoe, 60, 0}, Variant{}, 4, gen), ConfigError);
  CHECK(generate({Protocol::Mvmoe, 60, 45}, Variant{}, 4, gen).capacity[0].item<float>() == 45.0f);
}

TEST_CASE("mvmoe generator: time windows on [0, 3] that a dedicated route can always meet") {
  auto gen = seeded(3);
  const Instance inst = generate({Protocol::Mvmoe, 100, 0}, Variant::parse("VRPTW"), 400, gen);
  const auto start = customers(inst.tw_start), end = customers(inst.tw_end);
  CHECK(inst.tw_start.select(1, 0).eq(0).all().item<bool>());
  CHECK(inst.tw_end.select(1, 0).eq(3).all().item<bool>());
  CHECK(customers(inst.service).eq(0.2f).all().item<bool>());
  CHECK((start >= 0).all().item<bool>());
  CHECK((end <= 3).all().item<bool>());
  CHECK((end > start).all().item<bool>());
  CHECK(((end - start) <= 2.0f + 1e-5).all().item<bool>());  // half-width at most 1
  const auto t0 = (inst.locs.slice(1, 1) - inst.locs.slice(1, 0, 1)).norm(2, -1);
  CHECK(((torch::max(t0, start) + 0.2 + t0) <= 3 + 1e-5).all().item<bool>());  // the validity rule
  // The centre is uniform on [t0, 2.8 - t0]: unclamped windows are centred there.
  const auto centre = (start + end) / 2;
  const auto unclamped = (start > 0) & (end < 3);
  CHECK(((centre >= t0 - 1e-5) | ~unclamped).all().item<bool>());
  CHECK(((centre <= 2.8 - t0 + 1e-5) | ~unclamped).all().item<bool>());
  CHECK_NOTHROW(check_servable(inst));
}

TEST_CASE("routefinder generator: Bernoulli backhauls, capacity 30 + N/5") {
  auto gen = seeded(4);
  const Instance inst = generate({Protocol::RouteFinder, 100, 0}, Variant::parse("VRPB"), 500, gen);
  CHECK(inst.capacity[0].item<float>() == 50.0f);
  const auto pickup = customers(inst.backhaul) > 0, delivery = customers(inst.linehaul) > 0;
  CHECK((pickup ^ delivery).all().item<bool>());
  const double fraction = pickup.to(torch::kFloat64).mean().item<double>();
  CHECK(fraction == Approx(0.2).margin(0.01));  // 50 000 Bernoulli(0.2) draws
  CHECK_FALSE(pickup.eq(pickup[0].unsqueeze(0)).all().item<bool>());  // drawn per instance
  const auto values = (customers(inst.linehaul) + customers(inst.backhaul)) * 50;
  CHECK(torch::allclose(values, values.round(), 0, 1e-4));
  CHECK(values.min().item<float>() == Approx(1));
  CHECK(values.max().item<float>() == Approx(9));
  // Without B, the would-be pickups deliver instead.
  const Instance plain = generate({Protocol::RouteFinder, 100, 0}, Variant::parse("CVRP"), 10, gen);
  CHECK(customers(plain.backhaul).eq(0).all().item<bool>());
  CHECK((customers(plain.linehaul) > 0).all().item<bool>());
}

TEST_CASE("routefinder generator: time windows on [0, 4.6] and the sampled duration limit") {
  auto gen = seeded(5);
  const Instance inst = generate({Protocol::RouteFinder, 100, 0}, Variant::parse("VRPLTW"), 300, gen);
  const auto s = customers(inst.service), e = customers(inst.tw_start), l = customers(inst.tw_end);
  CHECK((s >= 0.15f).all().item<bool>());
  CHECK((s <= 0.18f).all().item<bool>());
  CHECK(((l - e) >= 0.18f - 1e-6).all().item<bool>());
  CHECK(((l - e) <= 0.20f + 1e-6).all().item<bool>());
  const auto d0 = (inst.locs.slice(1, 1) - inst.locs.slice(1, 0, 1)).norm(2, -1);
  CHECK((e >= d0 - 1e-6).all().item<bool>());
  CHECK(((l + s + d0) <= 4.6f + 1e-5).all().item<bool>());
  CHECK(inst.tw_end.select(1, 0).eq(4.6f).all().item<bool>());
  const auto reach = 2 * std::get<0>(d0.max(1));
  CHECK((inst.route_limit >= reach).all().item<bool>());
  CHECK((inst.route_limit <= torch::clamp_min(reach + 2e-6, 2.8) + 1e-6).all().item<bool>());
  CHECK_NOTHROW(check_servable(inst));
}

TEST_CASE("generators are deterministic in the seed") {
  for (Protocol p : {Protocol::Mvmoe, Protocol::RouteFinder}) {
    auto a = seeded(7), b = seeded(7), c = seeded(8);
    const Variant v = Variant::parse("OVRPBLTW");
    const Instance x = generate({p, 20, 0}, v, 16, a), y = generate({p, 20, 0}, v, 16, b), z = generate({p, 20, 0}, v, 16, c);
    CHECK(torch::equal(x.locs, y.locs));
    CHECK(torch::equal(x.tw_start, y.tw_start));
    CHECK(torch::equal(x.backhaul, y.backhaul));
    CHECK_FALSE(torch::equal(x.locs, z.locs));
  }
}

TEST_CASE("mixed batches: per-instance variants drawn uniformly from the pool") {
  auto gen = seeded(9);
  const auto& pool = protocol_variants(Protocol::Mvmoe);
  const auto picks = sample_variants(pool, 16000, gen);
  for (const auto& v : pool) {
    const auto count = std::count(picks.begin(), picks.end(), v);
    CHECK(count > 850);  // 1000 expected, sd ~31
    CHECK(count < 1150);
  }
  const auto mixed = sample_variants(pool, 64, gen);
  const Instance inst = generate({Protocol::RouteFinder, 20, 0}, mixed, gen);
  CHECK(inst.variants() == mixed);
  for (int64_t i = 0; i < 64; ++i) {
    const Variant& v = mixed[static_cast<std::size_t>(i)];
    CHECK(std::isinf(inst.route_limit[i].item<float>()) == !v.limit);
    CHECK(std::isinf(inst.tw_end[i][1].item<float>()) == !v.tw);
    if (!v.backhaul) CHECK(inst.backhaul[i].sum().item<float>() == 0);
  }
  CHECK_THROWS_AS(generate({Protocol::Mvmoe, 20, 0}, Variant::parse("VRPMB"), 2, gen), ConfigError);
}

TEST_CASE("routefinder generator: the duration-limit cap is an option (code 2.8, paper 3)") {
  auto gen = seeded(6);
  GeneratorOptions o{Protocol::RouteFinder, 20, 0};
  o.duration_limit_cap = 3.0;
  const Instance inst = generate(o, Variant::parse("VRPL"), 2000, gen);
  CHECK(inst.route_limit.max().item<double>() > 2.85);
  CHECK(inst.route_limit.max().item<double>() <= 3.0 + 1e-6);
  auto gen2 = seeded(6);
  CHECK(generate({Protocol::RouteFinder, 20, 0}, Variant::parse("VRPL"), 2000, gen2).route_limit.max().item<double>() <= 2.8 + 1e-6);
}
