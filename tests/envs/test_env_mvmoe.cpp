// Every MVMoE-protocol rule on hand-made instances; the expected masks are worked out by hand
// in the comments.
#include <catch2/catch.hpp>

#include <torch/types.h>

#include "core/error.h"
#include "envs/env.h"
#include "support/env_helpers.h"
#include "support/toy.h"

using namespace nco;
using namespace nco::test;

TEST_CASE("mvmoe capacity: a delivery needs load + 1e-5 >= demand") {
  Env env(make_instance(line_cvrp_toy()), single_trajectory());
  // At the depot after the forced first move: the depot is masked (standing on it), all customers fit.
  CHECK(env.steps() == 1);
  CHECK(feasible_row(env) == std::vector<int>{0, 1, 1, 1});
  CHECK(blocked_by(env, 0) == "visited");
  go(env, 1);  // load 1 - 0.4 = 0.6
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 1, 1});
  go(env, 2);  // load 0.1: customer 3 (0.2) no longer fits
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 0, 0});
  CHECK(blocked_by(env, 3) == "capacity");
  CHECK(context_row(env, ContextLayout::Mvmoe)[0] == Approx(0.1).margin(1e-6));
  go(env, 0);  // refilled
  CHECK(feasible_row(env) == std::vector<int>{0, 0, 0, 1});
  CHECK(close_to(context_row(env, ContextLayout::Mvmoe), {1, 0, 0, 0}));
  go(env, 3);
  CHECK_FALSE(env.done());
  go(env, 0);
  CHECK(env.done());
  // 0 -> 1 -> 2 -> 0 -> 3 -> 0 = 0.1 + 0.1 + 0.2 + 0.3 + 0.3
  CHECK(env.cost()[0][0].item<float>() == Approx(1.0).epsilon(1e-6));
  CHECK(env.actions()[0][0].equal(torch::tensor({0, 1, 2, 0, 3, 0}, torch::kLong)));
}

TEST_CASE("mvmoe capacity: an exact fill is allowed") {
  Toy t = line_cvrp_toy();
  t.nodes[2].delivery = 6;  // 0.4 + 0.6 = the whole capacity
  Env env(make_instance(t), single_trajectory());
  go(env, 1);
  CHECK(feasible_row(env)[2] == 1);
}

TEST_CASE("mvmoe finished trajectories may only pick the depot, and attend to it") {
  Env env(make_instance(line_cvrp_toy()), single_trajectory());
  for (int64_t node : {1, 2, 0, 3}) go(env, node);
  CHECK_FALSE(env.finished()[0][0].item<bool>());
  go(env, 0);
  CHECK(env.finished()[0][0].item<bool>());
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 0, 0});
  CHECK(unvisited_row(env) == std::vector<int>{1, 0, 0, 0});
  go(env, 0);  // padding keeps it finished, cost unchanged
  CHECK(env.done());
  CHECK(env.cost()[0][0].item<float>() == Approx(1.0).epsilon(1e-6));
}

TEST_CASE("mvmoe unvisited mask: visited customers and the depot while standing on it") {
  Env env(make_instance(line_cvrp_toy()), single_trajectory());
  CHECK(unvisited_row(env) == std::vector<int>{0, 1, 1, 1});
  go(env, 2);
  CHECK(unvisited_row(env) == std::vector<int>{1, 1, 0, 1});
}

TEST_CASE("mvmoe backhauls mix with deliveries, bounded by what was delivered") {
  // Capacity 10: 1 delivers 5, 2 picks up 3, 3 picks up 6, 4 delivers 2.
  Toy t;
  t.variant = Variant::parse("VRPB");
  t.nodes = {{0, 0}, {0.1f, 0, 5}, {0.2f, 0, 0, 3}, {0.3f, 0, 0, 6}, {0.4f, 0, 2}};
  Env env(make_instance(t), single_trajectory());
  // Leaving full (load 1), no pickup fits: load - q = 1 + 0.3 > 1 + eps.
  CHECK(feasible_row(env) == std::vector<int>{0, 1, 0, 0, 1});
  CHECK(blocked_by(env, 2) == "backhaul_capacity");
  go(env, 1);  // load 0.5: pickup 2 (0.3) fits, pickup 3 (0.6) does not
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 1, 0, 1});
  go(env, 2);  // load 0.8: a delivery after a pickup is fine (no precedence)
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 0, 0, 1});
  go(env, 4);  // load 0.6
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 0, 0, 0});
  go(env, 0);  // no delivery left: the vehicle leaves empty (load 0) and may collect 3
  CHECK(context_row(env, ContextLayout::Mvmoe)[0] == 0.0f);
  CHECK(feasible_row(env) == std::vector<int>{0, 0, 0, 1, 0});
  go(env, 3);
  go(env, 0);
  CHECK(env.done());
}

TEST_CASE("mvmoe backhaul POMO starts are the first 0.8 N linehauls") {
  Toy t;
  t.variant = Variant::parse("VRPB");
  t.nodes = {{0, 0}, {0.1f, 0, 1}, {0.2f, 0, 1}, {0.3f, 0, 0, 1}, {0.4f, 0, 1}, {0.5f, 0, 1}};
  Env env(make_instance(t, 2));
  CHECK(env.pomo() == 4);  // int(0.8 * 5)
  CHECK(env.start_nodes().equal(torch::tensor({{1, 2, 4, 5}, {1, 2, 4, 5}}, torch::kLong)));
  Toy few = t;
  few.nodes[1] = {0.1f, 0, 0, 1};  // only 3 linehauls for 4 starts
  CHECK_THROWS_WITH(Env(make_instance(few)), Catch::Contains("only 3 linehaul customers"));
}

TEST_CASE("mvmoe POMO starts without backhauls: customers 1..P") {
  Env env(make_instance(line_cvrp_toy()));
  CHECK(env.pomo() == 3);
  CHECK(env.start_nodes().equal(torch::tensor({{1, 2, 3}}, torch::kLong)));
  EnvOptions o;
  o.pomo_size = 2;
  CHECK(Env(make_instance(line_cvrp_toy()), o).start_nodes().equal(torch::tensor({{1, 2}}, torch::kLong)));
  o.pomo_size = 9;
  CHECK_THROWS_AS(Env(make_instance(line_cvrp_toy()), o), ConfigError);
}

namespace {

// Duration limit 3 on a line: 1 at (1, 0), 2 at (1.4, 0), 3 at (0.5, 0.6), 4 at (2.9, 0).
Toy limit_toy(bool open) {
  Toy t;
  t.variant = Variant::parse(open ? "OVRPL" : "VRPL");
  t.route_limit = 3;
  t.nodes = {{0, 0}, {1, 0, 1}, {1.4f, 0, 1}, {0.5f, 0.6f, 1}, {2.9f, 0, 1}};
  return t;
}

}  // namespace

TEST_CASE("mvmoe duration limit, closed: the return leg must fit") {
  Env env(make_instance(limit_toy(false)), single_trajectory());
  // From the depot: 4 needs 2.9 + 2.9 > 3.
  CHECK(feasible_row(env) == std::vector<int>{0, 1, 1, 1, 0});
  CHECK(blocked_by(env, 4) == "duration_limit");
  go(env, 1);
  go(env, 2);  // length 1.4; to 3: 1.4 + 1.0817 + 0.7810 = 3.26 > 3
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 0, 0, 0});
  CHECK(blocked_by(env, 3) == "duration_limit");
}

TEST_CASE("mvmoe duration limit, open: no return leg, the depot exempt") {
  Env env(make_instance(limit_toy(true)), single_trajectory());
  CHECK(feasible_row(env) == std::vector<int>{0, 1, 1, 1, 1});
  go(env, 1);
  go(env, 2);  // to 3: 1.4 + 1.0817 = 2.48 <= 3; to 4: 1.4 + 1.5 = 2.9 <= 3
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 0, 1, 1});
  go(env, 4);  // length 2.9: the depot (2.9 more) would break a closed route, but open routes need no return
  CHECK(feasible_row(env)[0] == 1);
  CHECK(close_to(context_row(env, ContextLayout::Mvmoe), {0.7f, 0, 2.9f, 1}));
}

namespace {

// Depot window [0, 3], service 0.2. 1 at (0.5, 0) window [1, 1.2]; 2 at (0.6, 0) window [0, 1.25];
// 3 at (0, 0.5) window [2.6, 2.9].
Toy tw_toy(bool open) {
  Toy t;
  t.variant = Variant::parse(open ? "OVRPTW" : "VRPTW");
  t.nodes = {{0, 0, 0, 0, 0, 3, 0},
             {0.5f, 0, 1, 0, 1.0f, 1.2f, 0.2f},
             {0.6f, 0, 1, 0, 0.0f, 1.25f, 0.2f},
             {0, 0.5f, 1, 0, 2.6f, 2.9f, 0.2f}};
  return t;
}

}  // namespace

TEST_CASE("mvmoe time windows, closed: waiting allowed, lateness and late returns forbidden") {
  Env env(make_instance(tw_toy(false)), single_trajectory());
  // 3: arrive 2.6 (waiting), back at 2.6 + 0.2 + 0.5 = 3.3 > 3.
  CHECK(feasible_row(env) == std::vector<int>{0, 1, 1, 0});
  CHECK(blocked_by(env, 3) == "tw_return");
  go(env, 1);  // arrive 0.5, wait to 1.0, service ends 1.2
  CHECK(context_row(env, ContextLayout::Mvmoe)[1] == Approx(1.2));
  // 2: arrive 1.3 > 1.25.
  CHECK(feasible_row(env) == std::vector<int>{1, 0, 0, 0});
  CHECK(blocked_by(env, 2) == "time_window");
  go(env, 0);
  CHECK(context_row(env, ContextLayout::Mvmoe)[1] == 0.0f);  // a new vehicle starts at time 0
}

TEST_CASE("mvmoe time windows, open: no return test, the depot exempt") {
  Env env(make_instance(tw_toy(true)), single_trajectory());
  CHECK(feasible_row(env) == std::vector<int>{0, 1, 1, 1});
  go(env, 3);  // service ends 2.8; the depot would be reached at 3.3 > 3, exempt for open routes
  CHECK(feasible_row(env)[0] == 1);
  CHECK(feasible_row(env)[1] == 0);  // 1's window closed long ago
}

TEST_CASE("mvmoe non-TW variants keep time at 0 and open routes pay no return legs") {
  Toy t = line_cvrp_toy();
  t.variant = Variant::parse("OVRP");
  Env env(make_instance(t), single_trajectory());
  for (int64_t node : {1, 2, 0, 3, 0}) {
    go(env, node);
    CHECK(context_row(env, ContextLayout::Mvmoe)[1] == 0.0f);
  }
  // 0 -> 1 -> 2 (-> 0 free) -> 3 (-> 0 free) = 0.1 + 0.1 + 0.3
  CHECK(env.cost()[0][0].item<float>() == Approx(0.5).epsilon(1e-6));
}

TEST_CASE("mvmoe mixed batches apply each instance's own rules") {
  // Row 0 closed VRPL, row 1 open OVRPL: the same move is feasible only for the open one.
  const Instance closed = make_instance(limit_toy(false));
  const Instance open = make_instance(limit_toy(true));
  Instance both = closed.repeat_blocks(2);
  both.open.slice(0, 1, 2).copy_(open.open);
  Env env(both, single_trajectory());
  env.step(torch::tensor({{1}, {1}}, torch::kLong));
  env.step(torch::tensor({{2}, {2}}, torch::kLong));
  CHECK(feasible_row(env, 0)[3] == 0);
  CHECK(feasible_row(env, 1)[3] == 1);
  CHECK_THROWS_AS(env.context(ContextLayout::RouteFinder), Error);
}

TEST_CASE("the x8 augmentation: the dihedral transforms, block by block") {
  Toy t = line_cvrp_toy();
  t.nodes[1].x = 0.1f;
  t.nodes[1].y = 0.3f;
  const Instance a = augment8(make_instance(t));
  REQUIRE(a.batch() == 8);
  const float expected[8][2] = {{0.1f, 0.3f}, {0.9f, 0.3f}, {0.1f, 0.7f}, {0.9f, 0.7f},
                                {0.3f, 0.1f}, {0.7f, 0.1f}, {0.3f, 0.9f}, {0.7f, 0.9f}};
  for (int k = 0; k < 8; ++k) {
    CHECK(a.locs[k][1][0].item<float>() == Approx(expected[k][0]));
    CHECK(a.locs[k][1][1].item<float>() == Approx(expected[k][1]));
    CHECK(a.linehaul[k].equal(a.linehaul[0]));
  }
  // A tour has the same length under every transform.
  Env env(a, single_trajectory());
  for (int64_t node : {1, 2, 0, 3, 0}) go(env, node);
  const auto cost = env.cost().view({8});
  CHECK(torch::allclose(cost, cost[0].expand({8}), 0, 1e-6));
}

TEST_CASE("instances no route can serve are reported with the rule") {
  Toy t = tw_toy(false);
  t.nodes[2].tw_end = 0.5f;  // 2 is 0.6 away: unreachable in time
  CHECK_THROWS_WITH(check_servable(make_instance(t)),
                    Catch::Contains("toy: instance 0: customer 2 cannot be served by any route: time_window"));
  Toy far = limit_toy(false);
  CHECK_THROWS_WITH(check_servable(make_instance(far)), Catch::Contains("customer 4") && Catch::Contains("duration_limit"));
  Toy b;
  b.variant = Variant::parse("VRPB");
  b.nodes = {{0, 0}, {0.1f, 0, 5}, {0.2f, 0, 0, 3}};
  CHECK_NOTHROW(check_servable(make_instance(b)));  // the pickup is served once deliveries are done
  CHECK_NOTHROW(check_servable(make_instance(tw_toy(true))));  // open: customer 3 needs no return
}
