// Every RouteFinder-protocol rule on hand-made instances (docs/PROTOCOLS.md §3.3):
// strict TW comparisons, capacity and length allow equality, precedence keyed on the current
// node, the relaxed MB rule and the depot override.
#include <catch2/catch.hpp>

#include <torch/types.h>

#include "core/error.h"
#include "envs/env.h"
#include "support/env_helpers.h"
#include "support/toy.h"

using namespace nco;
using namespace nco::test;

namespace {

Toy rf_toy(const char* variant) {
  Toy t;
  t.protocol = Protocol::RouteFinder;
  t.variant = Variant::parse(variant);
  return t;
}

}  // namespace

TEST_CASE("routefinder capacity: equality allowed, no epsilon") {
  Toy t = rf_toy("CVRP");
  t.nodes = {{0, 0}, {0.1f, 0, 5}, {0.2f, 0, 5}, {0.3f, 0, 1}};
  Env env(make_instance(t), single_trajectory());
  // At the depot nothing is visited yet; the depot itself is blocked while a customer is allowed.
  CHECK(feasible_row(env) == std::vector<int>{0, 1, 1, 1});
  CHECK(blocked_by(env, 0) == "depot");
  go(env, 1);
  go(env, 2);  // used 0.5 + 0.5 = 1.0: exactly full
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 0, 0});
  CHECK(blocked_by(env, 3) == "capacity");
  go(env, 0);
  go(env, 3);
  // RL4CO's done = every node flag set, the depot's included: it was set by the return after 2,
  // so the episode ends at customer 3. The cost closes the tour back to the depot.
  CHECK(env.done());
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 0, 0});  // padding: the depot only
  CHECK(env.cost()[0][0].item<float>() == Approx(0.1 + 0.1 + 0.2 + 0.3 + 0.3).epsilon(1e-6));
}

TEST_CASE("routefinder single-route tours end with an explicit return") {
  Toy t = rf_toy("CVRP");
  t.nodes = {{0, 0}, {0.1f, 0, 1}, {0.2f, 0, 1}};
  Env env(make_instance(t), single_trajectory());
  go(env, 1);
  go(env, 2);
  CHECK_FALSE(env.done());  // the depot flag is set only by returning to it
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 0});
  go(env, 0);
  CHECK(env.done());
}

TEST_CASE("routefinder B: pickups only after the route's deliveries") {
  // 1 delivers 3, 2 picks up 4, 3 delivers 2 (capacity 10).
  Toy t = rf_toy("VRPB");
  t.nodes = {{0, 0}, {0.1f, 0, 3}, {0.2f, 0, 0, 4}, {0.3f, 0, 2}};
  Env env(make_instance(t), single_trajectory());
  CHECK(feasible_row(env) == std::vector<int>{0, 1, 1, 1});  // a route may start with a pickup
  go(env, 1);
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 1, 1});
  go(env, 2);  // now carrying a pickup: no more deliveries on this route
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 0, 0});
  CHECK(blocked_by(env, 3) == "precedence");
  CHECK(close_to(context_row(env, ContextLayout::RouteFinder), {0.6f, 0.2f, 10}));  // available load counts the pickup
  CHECK(close_to(context_row(env, ContextLayout::Cada), {0.7f, 0.6f, 0.2f, 0.2f, 0}));
  go(env, 0);
  CHECK(feasible_row(env) == std::vector<int>{0, 0, 0, 1});
}

TEST_CASE("routefinder MB: the relaxed mixed rule") {
  // 1 picks up 4; 2 delivers 2; 3 delivers 7 (capacity 10).
  Toy t = rf_toy("VRPMB");
  t.nodes = {{0, 0}, {0.1f, 0, 0, 4}, {0.2f, 0, 2}, {0.3f, 0, 7}};
  Env env(make_instance(t), single_trajectory());
  go(env, 1);  // pickups on board 0.4: a delivery must fit in 1 - 0.4 = 0.6
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 1, 0});
  CHECK(blocked_by(env, 3) == "mixed_capacity");
  Toy precedence = t;
  precedence.variant = Variant::parse("VRPB");
  Env strict(make_instance(precedence), single_trajectory());
  go(strict, 1);
  CHECK(feasible_row(strict) == std::vector<int>{1, 0, 0, 0});  // class 1 forbids both deliveries
}

TEST_CASE("routefinder duration limit: equality allowed, open routes need no return") {
  Toy t = rf_toy("VRPL");
  t.route_limit = 1.0f;
  t.nodes = {{0, 0}, {0.5f, 0, 1}, {0, 0.75f, 1}};
  Env env(make_instance(t), single_trajectory());
  // 1: 0.5 + 0.5 = 1.0 is not > 1.0; 2: 0.75 + 0.75 = 1.5 > 1.
  CHECK(feasible_row(env) == std::vector<int>{0, 1, 0});
  CHECK(blocked_by(env, 2) == "duration_limit");
  CHECK(close_to(context_row(env, ContextLayout::RouteFinder), {1, 0, 1}));  // remaining distance
  Toy open = t;
  open.variant = Variant::parse("OVRPL");
  Env env_open(make_instance(open), single_trajectory());
  CHECK(feasible_row(env_open) == std::vector<int>{0, 1, 1});
}

TEST_CASE("routefinder time windows: strict lateness and return tests") {
  Toy t = rf_toy("VRPTW");
  // Depot window [0, 4.5]. 1 at 0.5 with window [0, 0.5]: arriving at 0.5 is late (strict <).
  // 2 at 0.5 with window [3.5, 4], service 0.5: back at 3.5 + 0.5 + 0.5 = 4.5, not < 4.5.
  t.nodes = {{0, 0, 0, 0, 0, 4.5f, 0}, {0.5f, 0, 1, 0, 0, 0.5f, 0}, {0, 0.5f, 1, 0, 3.5f, 4.0f, 0.5f}};
  Env env(make_instance(t), single_trajectory());
  CHECK(feasible_row(env)[1] == 0);
  CHECK(blocked_by(env, 1) == "time_window");
  CHECK(feasible_row(env)[2] == 0);
  CHECK(blocked_by(env, 2) == "tw_return");
  // With no customer allowed at the depot, the depot is (the override), so no row is ever empty.
  CHECK(feasible_row(env)[0] == 1);
  Toy open = t;
  open.variant = Variant::parse("OVRPTW");
  Env env_open(make_instance(open), single_trajectory());
  CHECK(feasible_row(env_open) == std::vector<int>{0, 0, 1});  // open routes skip the return test
  go(env_open, 2);
  CHECK(context_row(env_open, ContextLayout::RouteFinder)[1] == Approx(4.0));  // waited to 3.5, served 0.5
}

TEST_CASE("routefinder time advances as pure distance without time windows") {
  Toy t = rf_toy("OVRP");
  t.nodes = {{0, 0}, {0.3f, 0, 1}, {0.3f, 0.4f, 1}};
  Env env(make_instance(t), single_trajectory());
  go(env, 1);
  go(env, 2);
  CHECK(close_to(context_row(env, ContextLayout::RouteFinder), {0.8f, 0.7f, 10}));
  CHECK(close_to(context_row(env, ContextLayout::Cada), {0.8f, 1, 0.7f, 0.7f, 1}));
  go(env, 0);
  CHECK(env.cost()[0][0].item<float>() == Approx(0.7));  // the open route's return is free
  CHECK(unvisited_row(env) == std::vector<int>{1, 0, 0});  // FGE: the depot always attendable
}

TEST_CASE("routefinder POMO starts every customer whatever the variant") {
  Toy t = rf_toy("VRPB");
  t.nodes = {{0, 0}, {0.1f, 0, 0, 3}, {0.2f, 0, 2}, {0.3f, 0, 2}};
  Env env(make_instance(t, 2));
  CHECK(env.pomo() == 3);
  CHECK(env.start_nodes().equal(torch::tensor({{1, 2, 3}, {1, 2, 3}}, torch::kLong)));
  env.step(env.start_nodes());
  CHECK(env.actions().size(2) == 2);  // the depot, then the start
}

TEST_CASE("routefinder instances that cannot be served are reported") {
  Toy t = rf_toy("VRPTW");
  t.nodes = {{0, 0, 0, 0, 0, 4.5f, 0}, {0.5f, 0, 1, 0, 0, 0.5f, 0}};
  CHECK_THROWS_WITH(check_servable(make_instance(t)), Catch::Contains("customer 1") && Catch::Contains("time_window"));
  Toy ok = rf_toy("VRPB");
  ok.nodes = {{0, 0}, {0.1f, 0, 0, 3}};
  CHECK_NOTHROW(check_servable(make_instance(ok)));
}
