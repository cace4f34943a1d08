#include <catch2/catch.hpp>

#include <set>

#include "core/config.h"
#include "core/error.h"
#include "problem/env_config.h"
#include "problem/variant.h"

using namespace nco;

TEST_CASE("every spelling of a variant names the same flags") {
  const Variant v = Variant::parse("OVRPBLTW");
  CHECK(v.open);
  CHECK(v.backhaul);
  CHECK_FALSE(v.mixed);
  CHECK(v.limit);
  CHECK(v.tw);
  CHECK(Variant::parse("OCVRPBLTW") == v);
  CHECK(Variant::parse("ovrpbltw") == v);
  CHECK(Variant::parse("CVRP") == Variant{});
  CHECK(Variant::parse("CVRPTW") == Variant::parse("VRPTW"));
  CHECK(Variant::parse("OCVRP") == Variant::parse("OVRP"));
  const Variant mb = Variant::parse("OVRPMBTW");
  CHECK(mb.backhaul);
  CHECK(mb.mixed);
  CHECK(mb.name() == "OVRPMBTW");
  CHECK(mb.paper_name() == "OCVRPMBTW");
  CHECK(v.name() == "OVRPBLTW");
  CHECK(v.paper_name() == "OCVRPBLTW");
  CHECK(Variant{}.paper_name() == "CVRP");
}

TEST_CASE("unknown variant names are errors with the nearest name") {
  CHECK_THROWS_AS(Variant::parse("VRP"), ConfigError);
  CHECK_THROWS_AS(Variant::parse("VRPTWB"), ConfigError);  // constraints in canonical order only
  CHECK_THROWS_AS(Variant::parse(""), ConfigError);
  CHECK_THROWS_WITH(Variant::parse("OVRPBLWT"), Catch::Contains("unknown VRP variant 'OVRPBLWT'"));
  CHECK_THROWS_WITH(Variant::parse("OVRPBLWT"), Catch::Contains("did you mean 'OVRPBLTW'"));
}

TEST_CASE("protocols list their variants in the official order") {
  const auto& mvmoe = protocol_variants(Protocol::Mvmoe);
  const auto& rf = protocol_variants(Protocol::RouteFinder);
  REQUIRE(mvmoe.size() == 16);
  REQUIRE(rf.size() == 24);
  CHECK(mvmoe.front().name() == "CVRP");
  CHECK(mvmoe[5].name() == "OVRPTW");
  CHECK(mvmoe.back().name() == "OVRPBLTW");
  CHECK(rf[16].name() == "VRPMB");
  CHECK(rf.back().name() == "OVRPMBLTW");
  std::set<std::string> names;
  for (const auto& v : rf) names.insert(v.name());
  CHECK(names.size() == 24);
  for (const auto& v : mvmoe) CHECK_FALSE(v.mixed);
  CHECK(mvmoe_training_variants().size() == 6);
  CHECK_THROWS_WITH(require_variant_in(Variant::parse("VRPMB"), Protocol::Mvmoe), Catch::Contains("does not exist in the mvmoe protocol"));
  CHECK_NOTHROW(require_variant_in(Variant::parse("VRPMB"), Protocol::RouteFinder));
}

TEST_CASE("protocol names and capacities") {
  CHECK(parse_protocol("mvmoe") == Protocol::Mvmoe);
  CHECK(parse_protocol("RouteFinder") == Protocol::RouteFinder);
  CHECK_THROWS_WITH(parse_protocol("routefindr"), Catch::Contains("did you mean 'routefinder'"));
  CHECK(mvmoe::capacity_for(20) == 30);
  CHECK(mvmoe::capacity_for(50) == 40);
  CHECK(mvmoe::capacity_for(100) == 50);
  CHECK(mvmoe::capacity_for(200) == 70);
  CHECK_THROWS_AS(mvmoe::capacity_for(60), ConfigError);
  CHECK(routefinder::capacity_for(20) == 30);
  CHECK(routefinder::capacity_for(50) == 40);
  CHECK(routefinder::capacity_for(100) == 50);
  CHECK(routefinder::capacity_for(500) == 130);
  CHECK(routefinder::capacity_for(1000) == 230);
  CHECK(mvmoe::backhaul_pomo_size(50) == 40);
  CHECK(mvmoe::backhaul_pomo_size(100) == 80);
}

TEST_CASE("env config reads variants and rejects bad ones by key") {
  ConfigSchema env_schema;
  add_env_keys(env_schema);
  const Config c = Config::load(env_schema, {}, {"env.variants=[CVRP, OCVRPTW]", "env.size=20"});
  const EnvConfig env = read_env_config(c);
  REQUIRE(env.variants.size() == 2);
  CHECK(env.variants[1] == Variant::parse("OVRPTW"));
  const Config all = Config::load(env_schema, {}, {"env.protocol=routefinder", "env.variants=all"});
  CHECK(read_env_config(all).variants.size() == 24);
  const Config bad = Config::load(env_schema, {}, {"env.variants=[CVRP, VRPX]"});
  CHECK_THROWS_WITH(read_env_config(bad), Catch::Contains("'env.variants' entry 1"));
  const Config mb = Config::load(env_schema, {}, {"env.variants=VRPMB"});
  CHECK_THROWS_WITH(read_env_config(mb), Catch::Contains("mvmoe protocol"));
  const Config pomo = Config::load(env_schema, {}, {"env.pomo_size=80", "env.size=50"});
  CHECK_THROWS_WITH(read_env_config(pomo), Catch::Contains("env.pomo_size"));
}
