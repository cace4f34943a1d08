#include <catch2/catch.hpp>

#include <cmath>

#include "core/atomic_file.h"
#include "core/error.h"
#include "problem/dataset.h"
#include "problem/instance_files.h"
#include "problem/mvmoe_files.h"
#include "problem/rl4co_files.h"
#include "io/npy.h"
#include "io/pickle.h"
#include "support/temp_dir.h"

using namespace nco;
using nco::test::data_file;
using nco::test::TempDir;

namespace {

std::string slice_path(const std::string& variant, const std::string& prefix = "") {
  std::string low = variant;
  for (auto& c : low) c = static_cast<char>(std::tolower(c));
  return data_file("mvmoe/" + variant + "/" + prefix + low + "50_uniform.pkl");
}

void require_same(const InstanceSet& a, const InstanceSet& b) {
  REQUIRE(a.num == b.num);
  REQUIRE(a.size == b.size);
  CHECK(a.variants == b.variants);
  CHECK(a.locs == b.locs);
  CHECK(a.tw_start == b.tw_start);
  CHECK(a.tw_end == b.tw_end);
  CHECK(a.service == b.service);
  CHECK(a.route_limit == b.route_limit);
}

// A one-instance, layout-A pickle with the given coordinates and demands.
std::string tiny_pickle(double depot_x, const std::vector<double>& demand, double capacity) {
  io::pickle::Writer w;
  w.empty_list().mark().mark();
  const double depot[2] = {depot_x, 0.5};
  w.empty_list().mark().float_list(depot, 2).appends();
  w.empty_list().mark();
  for (std::size_t j = 0; j < demand.size(); ++j) {
    const double xy[2] = {0.1 * static_cast<double>(j), 0.2};
    w.float_list(xy, 2);
  }
  w.appends();
  w.float_list(demand.data(), demand.size()).number(capacity).tuple().appends();
  return w.finish();
}

}  // namespace

TEST_CASE("an MVMoE instance file reads as the official loader sees it") {
  const InstanceSet s = load_instances(slice_path("VRPBLTW"));
  REQUIRE(s.num == 20);
  REQUIRE(s.size == 50);
  CHECK(s.protocol == Protocol::Mvmoe);
  CHECK(s.variants[0] == Variant::parse("VRPBLTW"));
  // vrpbltw50_uniform.pkl[0] = ([[0.6478310227394104, 0.49835026264190674]], ..., [8.0, -9.0, 9.0, ...], 40.0, 3.0,
  //                             [0.2, ...], [1.2237282991409302, ...], [1.867897391319275, 3.0, ...])
  CHECK(s.locs[0] == static_cast<float>(0.6478310227394104));
  CHECK(s.locs[1] == static_cast<float>(0.49835026264190674));
  CHECK(s.linehaul[1] == 8.0f);
  CHECK(s.backhaul[2] == 9.0f);   // demand -9: a pickup
  CHECK(s.linehaul[2] == 0.0f);
  CHECK(s.capacity[0] == 40.0f);
  CHECK(s.route_limit[0] == 3.0f);
  CHECK(s.service[1] == 0.2f);
  CHECK(s.tw_start[1] == static_cast<float>(1.2237282991409302));
  CHECK(s.tw_end[1] == static_cast<float>(1.867897391319275));
  CHECK(s.tw_end[2] == 3.0f);
  CHECK(s.tw_start[0] == 0.0f);   // depot window [0, 3]
  CHECK(s.tw_end[0] == 3.0f);
}

TEST_CASE("backhaul files: floor(0.2 N) pickups at the same positions in every instance") {
  const InstanceSet s = load_instances(slice_path("VRPB"));
  const std::vector<int64_t> expected{9, 10, 11, 12, 13, 19, 26, 34, 37, 47};  // the file's backhaul positions (1-based), docs/PROTOCOLS.md §2.2
  for (int64_t i = 0; i < s.num; ++i) {
    std::vector<int64_t> pickups;
    for (int64_t j = 1; j <= s.size; ++j) {
      if (s.backhaul[s.node_index(i, j)] > 0) pickups.push_back(j);
    }
    CHECK(pickups == expected);
  }
}

TEST_CASE("non-TW, non-L variants get neutral attribute values") {
  const InstanceSet s = load_instances(slice_path("CVRP"));
  CHECK(std::isinf(s.route_limit[0]));
  CHECK(std::isinf(s.tw_end[5]));
  CHECK(s.service[5] == 0.0f);
  CHECK(s.backhaul[5] == 0.0f);
}

TEST_CASE("offset and num select records, and out of range is an error") {
  LoadOptions o;
  o.offset = 5;
  o.num = 3;
  const InstanceSet part = load_instances(slice_path("VRPL"), o);
  const InstanceSet all = load_instances(slice_path("VRPL"));
  REQUIRE(part.num == 3);
  CHECK(part.locs[0] == all.locs[all.node_index(5, 0) * 2]);
  o.offset = 18;
  o.num = 5;
  CHECK_THROWS_WITH(load_instances(slice_path("VRPL"), o), Catch::Contains("instances 18..22 requested, the file has 20"));
}

TEST_CASE("written .pkl files have the official layouts and read back identically") {
  TempDir dir;
  for (const char* name : {"CVRP", "OVRPB", "VRPL", "VRPTW", "OVRPBLTW"}) {
    const InstanceSet s = load_instances(slice_path(name));
    const std::string out = dir.file(std::string(name) + ".pkl");
    save_instances(out, s);
    LoadOptions o;
    o.variant = s.variants[0];
    const InstanceSet back = load_instances(out, o);
    require_same(s, back);
    CHECK(back.linehaul == s.linehaul);
    CHECK(back.backhaul == s.backhaul);
    CHECK(back.capacity == s.capacity);
    // The record layout: A = 4 fields, + route_limit for L, + 3 TW lists for TW.
    const auto doc = io::pickle::Document::parse(read_file(out), out);
    const auto& record = io::pickle::sequence(*io::pickle::sequence(doc.root(), "top")[0], "record");
    const Variant v = s.variants[0];
    CHECK(record.size() == 4 + (v.limit ? 1u : 0u) + (v.tw ? 3u : 0u));
    CHECK(io::pickle::sequence(*record[0], "depot").size() == 1);  // [[x, y]]
  }
}

TEST_CASE(".npz files round trip, every variant of the routefinder protocol") {
  TempDir dir;
  InstanceSet s = load_instances(slice_path("OVRPBLTW"));
  s.protocol = Protocol::RouteFinder;
  for (const auto& v : protocol_variants(Protocol::RouteFinder)) {
    InstanceSet t = s;
    for (auto& tv : t.variants) tv = v;
    // Strip what the variant lacks so the set is self-consistent.
    for (int64_t i = 0; i < t.num; ++i) {
      if (!v.limit) t.route_limit[static_cast<std::size_t>(i)] = kInf;
      for (int64_t j = 0; j <= t.size; ++j) {
        const auto k = t.node_index(i, j);
        if (!v.backhaul) {
          t.linehaul[k] += t.backhaul[k];
          t.backhaul[k] = 0;
        }
        if (!v.tw) t.tw_start[k] = 0, t.tw_end[k] = kInf, t.service[k] = 0;
      }
    }
    t.validate();
    const std::string out = dir.file(v.name() + ".npz");
    save_instances(out, t);
    const InstanceSet back = load_instances(out);
    require_same(t, back);
    for (std::size_t k = 0; k < t.linehaul.size(); ++k) {
      const float cap = t.capacity[k / static_cast<std::size_t>(t.nodes())];
      REQUIRE(back.linehaul[k] == t.linehaul[k] / cap);  // stored normalised, capacity 1
    }
    CHECK(back.capacity[0] == 1.0f);
  }
}

TEST_CASE("the variant is inferred from dataset paths") {
  CHECK(variant_from_path("data/VRPBLTW/vrpbltw50_uniform.pkl") == Variant::parse("VRPBLTW"));
  CHECK(variant_from_path("or_tools_200s_ovrp50_uniform.pkl") == Variant::parse("OVRP"));
  CHECK(variant_from_path("hgs_cvrp100_uniform.pkl") == Variant::parse("CVRP"));
  CHECK(variant_from_path("data/vrpmb/test/100.npz") == Variant::parse("VRPMB"));
  CHECK_FALSE(variant_from_path("my_instances.pkl").has_value());
}

TEST_CASE("reference solutions read into the MVMoE tour encoding") {
  const SolutionSet s = load_solutions(slice_path("VRPB", "or_tools_200s_"));
  REQUIRE(s.num() == 20);
  CHECK(s.costs[1] == Approx(6.869294161571613).epsilon(1e-15));
  CHECK(std::vector<int64_t>(s.tours[1].begin(), s.tours[1].begin() + 4) == std::vector<int64_t>{25, 47, 24, 4});
  for (const auto& tour : s.tours) {
    CHECK(tour.front() != 0);
    CHECK(tour.back() != 0);
  }
  CHECK(canonical_tour({0, 3, 0, 0, 5, 0, 0}) == std::vector<int64_t>{3, 0, 5});
}

TEST_CASE("RouteFinder solution files: depot-led padded actions and negated costs") {
  TempDir dir;
  const std::string path = dir.file("100_sol_pyvrp.npz");
  write_file_atomic(path, io::write_npz({{"actions", io::NpyArray::from_ints({0, 2, 1, 0, 3, 0, 0, 1, 0, 2, 3, 0}, {2, 6})},
                                         {"costs", io::NpyArray::from_floats({-4.5f, -3.25f}, {2})}}));
  const SolutionSet s = load_solutions(path);
  CHECK(s.tours[0] == std::vector<int64_t>{2, 1, 0, 3});
  CHECK(s.tours[1] == std::vector<int64_t>{1, 0, 2, 3});
  CHECK(s.costs == std::vector<double>{4.5, 3.25});
}

TEST_CASE("bad dataset files are one-line data errors naming the file and record") {
  TempDir dir;
  const std::string good = read_file(slice_path("VRPTW"));
  const auto cut = dir.write("cut_vrptw50_uniform.pkl", good.substr(0, good.size() / 2));
  CHECK_THROWS_WITH(load_instances(cut), Catch::Contains(cut) && Catch::Contains("truncated"));
  std::string corrupt = good;
  corrupt[11] = '\xff';  // the first opcode after PROTO and FRAME
  CHECK_THROWS_WITH(load_instances(dir.write("bad_vrptw50_uniform.pkl", corrupt)), Catch::Contains("opcode 0xff"));
  io::pickle::Writer dict;
  dict.empty_dict();
  CHECK_THROWS_WITH(load_instances(dir.write("dict_vrptw50_uniform.pkl", dict.finish())), Catch::Contains("expected a list, got a dict"));

  LoadOptions as_cvrp;
  as_cvrp.variant = Variant::parse("CVRP");
  CHECK_THROWS_WITH(load_instances(slice_path("VRPTW"), as_cvrp), Catch::Contains("record 0 has 7 fields, layout C"));
  CHECK_THROWS_WITH(load_instances(slice_path("VRPB"), as_cvrp), Catch::Contains("pickup demand in variant CVRP"));

  const auto nan = dir.write("nan_cvrp5.pkl", tiny_pickle(std::nan(""), {1, 2, 3}, 10));
  CHECK_THROWS_WITH(load_instances(nan), Catch::Contains("record 0: node 0: coordinate (nan, 0.5) is not finite"));
  const auto heavy = dir.write("heavy_cvrp5.pkl", tiny_pickle(0.5, {1, 12, 3}, 10));
  CHECK_THROWS_WITH(load_instances(heavy), Catch::Contains("node 2: demand 12 exceeds the capacity 10"));
  CHECK_THROWS_WITH(load_instances(dir.write("mystery.pkl", tiny_pickle(0.5, {1}, 10))), Catch::Contains("cannot tell the variant"));
  CHECK_THROWS_WITH(load_instances(dir.file("missing_cvrp50.pkl")), Catch::Contains("cannot open"));
  CHECK_THROWS_WITH(load_instances(dir.write("data.csv", "x")), Catch::Contains("unknown dataset format"));

  const auto npz = dir.write("partial.npz", io::write_npz({{"locs", io::NpyArray::from_floats({0, 0, 1, 1}, {1, 2, 2})}}));
  CHECK_THROWS_WITH(load_instances(npz), Catch::Contains("no array 'demand_linehaul'"));
  const auto wrong = dir.write("wrong.npz", io::write_npz({{"locs", io::NpyArray::from_floats({0, 0, 1, 1}, {1, 2, 2})},
                                                           {"demand_linehaul", io::NpyArray::from_floats({0.1f, 0.2f}, {1, 2})}}));
  CHECK_THROWS_WITH(load_instances(wrong), Catch::Contains("'demand_linehaul' has shape [1, 2], expected [1, 1]"));
}

TEST_CASE("one table of instance formats: each bundled format reads through it, and any other file gets one error") {
  // MVMoE .pkl, RouteFinder .npz, CVRPLib .vrp with its .sol, Solomon .txt, ReLD's LKH text.
  InstanceFileOptions slice;
  slice.offset = 1;
  slice.num = 2;
  const InstanceFile pkl = read_instance_file(data_file("mvmoe/VRPTW/vrptw50_uniform.pkl"), slice);
  CHECK(pkl.instances.num == 2);
  CHECK(pkl.instances.variants.front() == Variant::parse("VRPTW"));  // from the file name
  CHECK_FALSE(pkl.references);
  CHECK(read_instance_file(data_file("routefinder/cvrp/test/50.npz"), slice).instances.num == 2);
  InstanceFileOptions with_sol;
  with_sol.reference = data_file("cvrplib/X-n101-k25.sol");
  const InstanceFile vrp = read_instance_file(data_file("cvrplib/X-n101-k25.vrp"), with_sol);
  CHECK(vrp.instances.num == 1);
  REQUIRE(vrp.references);
  CHECK(vrp.cost_scale == 1000.0);
  CHECK(read_instance_file(data_file("solomon/C101.txt")).instances.num == 1);
  const InstanceFile lkh = read_instance_file(data_file("reld/vrp200_test_lkh_first2.txt"));
  CHECK(lkh.instances.num == 2);
  CHECK(lkh.references);  // the LKH tours ride along

  // Past the end of a one-instance file; an unknown extension names every format of the table.
  InstanceFileOptions past;
  past.offset = 1;
  CHECK_THROWS_WITH(read_instance_file(data_file("cvrplib/X-n101-k25.vrp"), past), Catch::Contains("holds 1 instance(s)"));
  TempDir dir;
  const std::string csv = dir.write("x.csv", "1,2\n");
  CHECK_THROWS_WITH(read_instance_file(csv), Catch::Contains("x.csv: unknown instance file format") &&
                                             Catch::Contains(".pkl") && Catch::Contains(".npz") &&
                                             Catch::Contains(".vrp") && Catch::Contains(".txt"));
}
