#include <catch2/catch.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/solomon.h"
#include "io/vrplib.h"
#include "support/temp_dir.h"

using namespace nco;
using namespace nco::io;

TEST_CASE("CVRPLib X-n101-k25 instance and solution") {
  const auto path = test::data_file("cvrplib/X-n101-k25.vrp");
  const VrplibInstance inst = parse_vrplib(read_file(path), path);
  CHECK(inst.name == "X-n101-k25");
  CHECK(inst.capacity == 206);
  CHECK(inst.num_customers() == 100);
  CHECK(inst.coords[0] == std::array<double, 2>{365, 689});  // node 1 is the depot
  CHECK(inst.demands[0] == 0);
  CHECK(inst.coords[1] == std::array<double, 2>{146, 180});
  const auto sol_path = test::data_file("cvrplib/X-n101-k25.sol");
  const VrplibSolution sol = parse_vrplib_solution(read_file(sol_path), sol_path);
  CHECK(sol.routes.size() == 26);
  CHECK(sol.routes[0] == std::vector<int64_t>{31, 46, 35});
  CHECK(sol.cost == 27591);
  std::size_t visits = 0;
  for (const auto& r : sol.routes) visits += r.size();
  CHECK(visits == 100);
}

TEST_CASE("VRPLIB errors name the line") {
  const std::string head = "NAME : t\nTYPE : CVRP\nDIMENSION : 3\nEDGE_WEIGHT_TYPE : EUC_2D\nCAPACITY : 10\n";
  const std::string coords = "NODE_COORD_SECTION\n1 0 0\n2 1 1\n3 2 2\n";
  const std::string demand = "DEMAND_SECTION\n1 0\n2 3\n3 4\nDEPOT_SECTION\n1\n-1\nEOF\n";
  CHECK(parse_vrplib(head + coords + demand, "ok.vrp").num_customers() == 2);
  CHECK_THROWS_WITH(parse_vrplib(head + "NODE_COORD_SECTION\n1 0 zero\n" + demand, "bad.vrp"), Catch::Contains("bad.vrp:7: bad y"));
  CHECK_THROWS_WITH(parse_vrplib(head + "NODE_COORD_SECTION\n1 0 0\n2 1 1\n" + demand, "short.vrp"),
                    Catch::Contains("DIMENSION 3 but 2 coordinates"));
  std::string explicit_weights = head + coords + demand;
  explicit_weights.replace(explicit_weights.find("EUC_2D"), 6, "EXPLICIT");
  CHECK_THROWS_WITH(parse_vrplib(explicit_weights, "w.vrp"), Catch::Contains("not supported"));
  CHECK_THROWS_WITH(parse_vrplib_solution("Route #1: 1 x 3\n", "s.sol"), Catch::Contains("s.sol:1: bad node id 'x'"));
  CHECK_THROWS_AS(parse_vrplib_solution("", "empty.sol"), DataError);
}

TEST_CASE("Solomon C101") {
  const auto path = test::data_file("solomon/C101.txt");
  const SolomonInstance inst = parse_solomon(read_file(path), path);
  CHECK(inst.name == "C101");
  CHECK(inst.vehicles == 25);
  CHECK(inst.capacity == 200);
  REQUIRE(inst.nodes.size() == 101);
  CHECK(inst.nodes[0].due == 1236);
  CHECK(inst.nodes[1].x == 45);
  CHECK(inst.nodes[1].demand == 10);
  CHECK(inst.nodes[1].ready == 912);
  CHECK(inst.nodes[1].service == 90);
}

TEST_CASE("Solomon errors name the line") {
  const std::string ok = "T\n\nVEHICLE\nNUMBER CAPACITY\n 2 50\n\nCUSTOMER\nCUST NO. X\n 0 1 2 0 0 100 0\n 1 3 4 5 0 50 1\n";
  CHECK(parse_solomon(ok, "ok.txt").nodes.size() == 2);
  CHECK_THROWS_WITH(parse_solomon(ok + " 3 1 1 1 0 9 1\n", "seq.txt"), Catch::Contains("out of sequence"));
  CHECK_THROWS_WITH(parse_solomon(ok + " 2 1 1\n", "cols.txt"), Catch::Contains("cols.txt:11: a customer row needs 7"));
  CHECK_THROWS_AS(parse_solomon("nothing here\n", "x.txt"), DataError);
}
