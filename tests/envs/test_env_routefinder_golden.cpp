// The RouteFinder-protocol environment against the official one (ai4co/routefinder 1abcb76 on
// rl4co 7a15396; ../shared/golden/routefinder/env): for each of the 24 variants, 4 generated
// instances of 20 customers fed to our env, and
//  * the reset mask of the batch;
//  * 8 random rollouts (uniform over the official mask): every mask before each action, every
//    post-step state (node, time, route length, both load counters), the final mask, when the
//    episode ends, and the cost;
//  * the official nearest-neighbour rollout of the batch (finished rows padded with the depot):
//    every mask and the costs;
//  * 5 fixed action sequences, most of them infeasible: whether the mask allowed each action,
//    `done` after each step, the cost, and the official validity verdict.
// States and masks are compared exactly (float32 in the official operation order); costs to
// 1e-6 relative (a sum over the tour in another order).
//
// The official code disagrees with itself in places (its validity check is non-strict on time
// windows where the mask is strict, checks the route limit only on legs actually driven, and tests
// B precedence on the pickups on board where the mask looks at the current node's pickup); our
// checker follows the mask. The verdicts are compared as: a tour passes the official check iff
// our checker finds it feasible, and the rule the official check names first is among the rules
// our replay finds violated. All 480 verdicts (120 fixed tours x 4 instances) agree on both counts. CaDA's env (CIAM-Group/CaDA
// d528f61, folder 100/; ../shared/golden/cada/env) is the same env without MB: its 16 variants
// pass the same checks, except that its validity check has no precedence test, so the 12 verdicts
// (of 320) where it passes a tour that breaks precedence only are infeasible for us, as for its mask.
#include <catch2/catch.hpp>

#include <torch/types.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "envs/checker.h"
#include "envs/env.h"
#include "envs/instance.h"
#include "support/rl4co_golden.h"
#include "support/skip.h"

using namespace nco;
using namespace nco::test;
using json = nlohmann::json;

namespace {

EnvOptions one_trajectory() {
  EnvOptions o;
  o.multi_start = false;
  o.pomo_size = 1;
  return o;
}

std::vector<int64_t> bool_row(const at::Tensor& t) {
  const auto c = t.to(torch::kLong).contiguous();
  return std::vector<int64_t>(c.data_ptr<int64_t>(), c.data_ptr<int64_t>() + c.numel());
}
std::vector<int64_t> json_ints(const json& row) {
  std::vector<int64_t> out;
  for (const auto& v : row) out.push_back(v.is_boolean() ? static_cast<int64_t>(v.get<bool>()) : v.get<int64_t>());
  return out;
}

std::map<std::string, at::Tensor> state_of(const Env& env) {
  std::map<std::string, at::Tensor> out;
  for (const auto& [name, t] : env.state_variables()) out[name] = t;
  return out;
}

// The official state names and ours.
const std::pair<const char*, const char*> kStateNames[] = {{"current_time", "current_time"},
                                                           {"current_route_length", "route_length"},
                                                           {"used_capacity_linehaul", "used_linehaul"},
                                                           {"used_capacity_backhaul", "used_backhaul"}};

double relative(double ours, double theirs) { return std::abs(ours - theirs) / std::max(std::abs(theirs), 1e-30); }

// The official validity check's first failing assertion, as the mask rules that forbid the same.
std::set<std::string> rules_for_official(const std::string& verdict) {
  if (verdict.find("before deadline") != std::string::npos) return {"time_window", "tw_return"};
  if (verdict.find("distance limit") != std::string::npos) return {"duration_limit"};
  if (verdict.find("more linehaul than capacity") != std::string::npos ||
      verdict.find("capacity for demand_linehaul") != std::string::npos) {
    return {"capacity"};
  }
  if (verdict.find("more backhaul than capacity") != std::string::npos ||
      verdict.find("capacity for demand_backhaul") != std::string::npos) {
    return {"backhaul_capacity"};
  }
  if (verdict.find("precedence") != std::string::npos) return {"precedence"};
  if (verdict.find("not enough load") != std::string::npos) return {"mixed_capacity"};
  FAIL("an official verdict this test does not know: " << verdict);
  return {};
}

}  // namespace

namespace {

// Every golden of `dir` (index.json lists its variants) against our env.
// `checks_precedence`: whether the official validity check tests B precedence (CaDA's does not,
// though its mask enforces it; a tour its check passes may then break precedence only).
void check_env_goldens(const std::string& dir, bool checks_precedence) {
  const json index = read_json(dir + "index.json");
  int64_t variants = 0;
  for (const json& entry : index["variants"]) {
    const Variant v = Variant::parse(entry["variant"].get<std::string>());
    const json file = read_json(dir + entry["file"].get<std::string>());
    REQUIRE(file["variant"].get<std::string>() == v.name());
    const Instance batch = golden_instance(file);
    ++variants;

    DYNAMIC_SECTION(v.name() << ": the reset mask") {
      const Env env(batch, one_trajectory());
      for (int64_t i = 0; i < batch.batch(); ++i) {
        CHECK(bool_row(env.feasible()[i][0]) == json_ints(file["reset_state"]["action_mask"][static_cast<std::size_t>(i)]));
      }
    }

    DYNAMIC_SECTION(v.name() << ": random rollouts, every mask and post-step state") {
      for (int64_t i = 0; i < batch.batch(); ++i) {
        for (const json& roll : file["random_rollouts"][static_cast<std::size_t>(i)]) {
          Env env(batch.slice(i, i + 1), one_trajectory());
          const auto& actions = roll["actions"];
          for (std::size_t t = 0; t < actions.size(); ++t) {
            INFO(v.name() << " instance " << i << " sampler seed " << roll["sampler_seed"] << " step " << t);
            CHECK(bool_row(env.feasible()[0][0]) == json_ints(roll["masks"][t]));
            REQUIRE_FALSE(env.done());
            const auto a = actions[t].get<int64_t>();
            env.step(torch::full({1, 1}, a, torch::kLong));
            const json& want = roll["states_after"][t];
            const auto ours = state_of(env);
            CHECK(ours.at("current_node").item<int64_t>() == want["current_node"].get<int64_t>());
            for (const auto& [theirs, mine] : kStateNames) {
              INFO(theirs);
              CHECK(ours.at(mine).item<float>() == as_float(want[theirs]));  // bit for bit
            }
          }
          CHECK(env.done());
          CHECK(bool_row(env.feasible()[0][0]) == json_ints(roll["final_mask"]));
          CHECK(relative(env.cost().item<double>(), as_float(roll["cost"])) <= 1e-6);
          CHECK(roll["valid"].get<std::string>() == "ok");
        }
      }
    }

    if (file.contains("nn_greedy_rollout")) DYNAMIC_SECTION(v.name() << ": the nearest-neighbour rollout of the batch") {
      const json& nn = file["nn_greedy_rollout"];
      Env env(batch, one_trajectory());
      const std::size_t steps = nn["actions_padded"][0].size();
      for (std::size_t t = 0; t < steps; ++t) {
        auto action = torch::zeros({batch.batch(), 1}, torch::kLong);
        for (int64_t i = 0; i < batch.batch(); ++i) {
          INFO(v.name() << " instance " << i << " step " << t);
          CHECK(bool_row(env.feasible()[i][0]) == json_ints(nn["masks_padded"][static_cast<std::size_t>(i)][t]));
          action[i][0] = nn["actions_padded"][static_cast<std::size_t>(i)][t].get<int64_t>();
        }
        env.step(action);
      }
      CHECK(env.done());
      for (int64_t i = 0; i < batch.batch(); ++i) {
        CHECK(relative(env.cost()[i][0].item<double>(), as_float(nn["cost"][static_cast<std::size_t>(i)])) <= 1e-6);
        CHECK(nn["valid"][static_cast<std::size_t>(i)].get<std::string>() == "ok");
      }
    }

    DYNAMIC_SECTION(v.name() << ": fixed tours: masks, done, costs and the official verdicts") {
      for (const auto& [name, tour] : file["fixed_tours"].items()) {
        const auto actions = tour["actions"].get<std::vector<int64_t>>();
        Env env(batch, one_trajectory());
        std::vector<std::set<std::string>> violated(static_cast<std::size_t>(batch.batch()));
        for (std::size_t t = 0; t < actions.size(); ++t) {
          const auto action = torch::full({batch.batch(), 1}, actions[t], torch::kLong);
          const auto terms = env.explain();
          for (int64_t i = 0; i < batch.batch(); ++i) {
            const auto ui = static_cast<std::size_t>(i);
            INFO(v.name() << " " << name << " instance " << i << " step " << t << " action " << actions[t]);
            const bool allowed = env.feasible()[i][0][actions[t]].item<bool>();
            CHECK(static_cast<int64_t>(allowed) == tour["mask_allowed_per_step"][ui][t].get<int64_t>());
            if (!allowed) {
              for (const auto& term : terms) {
                if (term.blocked[i][0][actions[t]].item<bool>()) violated[ui].insert(term.rule);
              }
            }
          }
          env.step(action);
          for (int64_t i = 0; i < batch.batch(); ++i) {
            INFO(v.name() << " " << name << " instance " << i << " step " << t);
            CHECK(env.finished()[i][0].item<bool>() == tour["done_per_step"][static_cast<std::size_t>(i)][t].get<bool>());
          }
        }
        SolutionSet sols;
        sols.source = v.name() + " " + name;
        for (int64_t i = 0; i < batch.batch(); ++i) {
          sols.tours.push_back(canonical_tour(actions));
          sols.costs.push_back(0.0);
        }
        const auto records = check_solutions(batch, sols);
        for (int64_t i = 0; i < batch.batch(); ++i) {
          const auto ui = static_cast<std::size_t>(i);
          const auto verdict = tour["valid"][ui].get<std::string>();
          INFO(v.name() << " " << name << " instance " << i << ": official " << verdict << "; ours "
                        << (records[ui].feasible ? "feasible" : records[ui].rule));
          CHECK(relative(env.cost()[i][0].item<double>(), as_float(tour["cost"][ui])) <= 1e-6);
          if (!checks_precedence && verdict == "ok" && !records[ui].feasible) {
            INFO("the official check has no precedence test: the tour may break precedence, and nothing else");
            CHECK(violated[ui] == std::set<std::string>{"precedence"});
            continue;
          }
          CHECK(records[ui].feasible == (verdict == "ok"));
          if (verdict != "ok") {
            const auto wanted = rules_for_official(verdict);
            bool found = false;
            for (const auto& r : wanted) found = found || violated[ui].count(r) > 0;
            CHECK(found);
          }
        }
      }
    }
  }
  CHECK(variants == static_cast<int64_t>(index["variants"].size()));
}

}  // namespace

TEST_CASE("the RouteFinder env reproduces the official masks, states and costs on all 24 variants", "[env][golden]") {
  const std::string dir = std::string(NCO_SHARED_DIR) + "/golden/routefinder/env/";
  if (!std::filesystem::exists(dir + "index.json")) NCO_SKIP(Missing::Data, "no official RouteFinder env goldens at " + dir);
  REQUIRE(read_json(dir + "index.json")["variants"].size() == protocol_variants(Protocol::RouteFinder).size());
  check_env_goldens(dir, true);
}

TEST_CASE("the RouteFinder env reproduces CaDA's official env on its 16 variants", "[env][golden]") {
  const std::string dir = std::string(NCO_SHARED_DIR) + "/golden/cada/env/";
  if (!std::filesystem::exists(dir + "index.json")) NCO_SKIP(Missing::Data, "no official CaDA env goldens at " + dir);
  REQUIRE(read_json(dir + "index.json")["variants"].size() == 16);
  check_env_goldens(dir, false);
}
