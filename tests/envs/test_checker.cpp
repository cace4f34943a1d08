// The solution checker: hand-made tours with known verdicts, and the official env's verdicts
// on the OR-Tools reference tours of the first 20 instances of every N=50 variant.
#include <catch2/catch.hpp>

#include <fstream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/strings.h"
#include "envs/checker.h"
#include "problem/dataset.h"
#include "support/temp_dir.h"
#include "support/toy.h"

using namespace nco;
using namespace nco::test;

namespace {

Instance toy_cvrp() { return make_instance(line_cvrp_toy(), 5); }

SolutionSet tours(std::vector<std::vector<int64_t>> t) {
  SolutionSet s;
  s.source = "toy.sol";
  s.tours = std::move(t);
  s.costs.assign(s.tours.size(), 1.0);
  return s;
}

}  // namespace

TEST_CASE("hand-made tours get the verdicts worked out by hand") {
  const auto records = check_solutions(toy_cvrp(), tours({{1, 2, 0, 3}, {1, 2, 3}, {1, 2}, {1, 1, 2, 0, 3}, {3, 0, 2, 1}}));
  REQUIRE(records.size() == 5);
  CHECK(records[0].feasible);
  CHECK(records[0].cost == Approx(1.0).epsilon(1e-6));
  CHECK(records[0].violations == 0);
  // 0 1 2 3: after 1 and 2 the load is 0.1 and 3 needs 0.2.
  CHECK_FALSE(records[1].feasible);
  CHECK(records[1].rule == "capacity");
  CHECK(records[1].step == 3);
  CHECK(records[1].node == 3);
  CHECK(records[1].prev_node == 2);
  CHECK(records[1].excess == Approx(0.1).margin(1e-6));
  CHECK(records[2].rule == "incomplete");
  CHECK(records[3].rule == "visited");
  CHECK(records[3].step == 2);
  CHECK(records[4].feasible);
  CHECK(records[4].cost == Approx(0.6 + 0.4).epsilon(1e-6));  // 0 3 0 2 1 0
}

TEST_CASE("corrupt solutions and mismatched counts are data errors") {
  CHECK_THROWS_WITH(check_solutions(toy_cvrp(), tours({{1, 7}, {}, {}, {}, {}})),
                    Catch::Contains("solution 0: node 7 at position 1 does not exist"));
  CHECK_THROWS_WITH(check_solutions(toy_cvrp(), tours({{1, 2, 3}})), Catch::Contains("1 solutions for 5 instances"));
}

TEST_CASE("demands are normalised as the official loader does") {
  // golden env: the official loader's float32 demand / capacity for instance 0 of VRPBLTW50.
  const InstanceSet set = load_instances(data_file("mvmoe/VRPBLTW/vrpbltw50_uniform.pkl"));
  const Instance inst = Instance::from_set(set);
  const auto signed_demand = inst.linehaul - inst.backhaul;
  CHECK(signed_demand[0][1].item<float>() == 8.0f / 40.0f);
  CHECK(signed_demand[0][2].item<float>() == -9.0f / 40.0f);
}

namespace {

std::string our_rule(const std::string& official) {
  static const std::map<std::string, std::string> names{{"exceed_capacity(backhaul)", "backhaul_capacity"},
                                                        {"demand_too_large", "capacity"},
                                                        {"route_too_large", "duration_limit"},
                                                        {"out_of_tw", "time_window"},
                                                        {"fail_return_depot", "tw_return"},
                                                        {"visited", "visited"}};
  const auto it = names.find(official);
  return it == names.end() ? "?" + official : it->second;
}

}  // namespace

TEST_CASE("verdicts equal the official env's on the OR-Tools references (golden/env)") {
  for (const auto& v : protocol_variants(Protocol::Mvmoe)) {
    DYNAMIC_SECTION(v.name()) {
      const std::string low = to_lower(v.name());
      std::ifstream in(std::string(NCO_TEST_DATA_DIR) + "/../golden/env/" + low + ".json");
      REQUIRE(in.good());
      const auto golden = nlohmann::json::parse(in);
      const auto dir = "mvmoe/" + v.name() + "/";
      const InstanceSet set = load_instances(data_file(dir + low + "50_uniform.pkl"));
      const SolutionSet sols = load_solutions(data_file(dir + "or_tools_200s_" + low + "50_uniform.pkl"));
      const auto records = check_solutions(Instance::from_set(set), sols);
      const auto& expected = golden["instances"];
      REQUIRE(records.size() == expected.size());
      for (std::size_t i = 0; i < records.size(); ++i) {
        const auto& g = expected[i];
        const auto& r = records[i];
        INFO("instance " << i);
        CHECK(r.feasible == g["feasible_under_env"].get<bool>());
        CHECK(r.violations == g["num_forbidden_steps"].get<int64_t>());
        CHECK(r.cost == Approx(g["env_cost"].get<double>()).margin(2e-6));
        if (!r.feasible) {
          const auto& first = g["forbidden_steps"][0];
          CHECK(r.step == first["step"].get<int64_t>());
          CHECK(r.node == first["node"].get<int64_t>());
          CHECK(r.prev_node == first["prev_node"].get<int64_t>());
          std::set<std::string> want;
          for (const auto& reason : first["reasons"]) want.insert(our_rule(reason.get<std::string>()));
          const auto got_list = split(r.rule, '+');
          CHECK(std::set<std::string>(got_list.begin(), got_list.end()) == want);
          const auto official_rule = first["reasons"][0].get<std::string>();
          CHECK(r.excess == Approx(first["excess"][official_rule].get<double>()).margin(1e-6));
        }
      }
    }
  }
}
