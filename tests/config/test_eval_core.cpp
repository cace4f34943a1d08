// The torch-free half of evaluation: gap arithmetic, suites, eval.* config, benchmark readers.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/error.h"
#include "problem/benchmark_files.h"
#include "support/temp_dir.h"
#include "config/eval_config.h"
#include "config/gaps.h"
#include "config/suites.h"

using namespace nco;
using namespace nco::train;
using namespace nco::test;

TEST_CASE("the gap is the mean of the per-instance gaps, and missing references are counted and left out") {
  // Costs 11 vs 10 (10%) and 30 vs 20 (50%): the mean of the gaps is 30%, the gap of the means 36.7%.
  std::vector<InstanceScore> s{{0, 11.0, 12.0, 10.0}, {1, 30.0, 30.0, 20.0}, {2, 7.0, 8.0, std::nullopt}};
  const GapSummary g = summarize(s);
  CHECK(g.instances == 3);
  CHECK(g.with_reference == 2);
  CHECK(g.reference_missing == 1);
  CHECK(g.obj == Approx(16.0));
  CHECK(g.obj_noaug == Approx(50.0 / 3.0));
  CHECK(*g.ref_obj == Approx(15.0));
  CHECK(*g.gap_pct == Approx(30.0));
  CHECK(*g.gap_noaug_pct == Approx((20.0 + 50.0) / 2));
  CHECK(!summarize({{0, 1.0, 1.0, std::nullopt}}).gap_pct);

  CHECK(usable_reference(3.5) == 3.5);
  CHECK(!usable_reference(std::nan("")));
  CHECK(!usable_reference(0.0));
  CHECK(!usable_reference(-2.0));
  CHECK(!usable_reference(INFINITY));
}

TEST_CASE("references the env refuses are counted, and the gap over the accepted ones is given beside the gap over all") {
  // Gaps 10 %, 50 % and 20 %; the second reference tour is refused by the env's rules.
  std::vector<InstanceScore> s{{0, 11.0, 11.0, 10.0}, {1, 30.0, 30.0, 20.0}, {2, 12.0, 12.0, 10.0}};
  for (auto& x : s) x.ref_checked = true;
  s[1].ref_refused = true;
  const GapSummary g = summarize(s);
  CHECK(g.references_checked);
  CHECK(g.reference_refused == 1);
  CHECK(*g.gap_pct == Approx((10.0 + 50.0 + 20.0) / 3));
  CHECK(*g.gap_accepted_pct == Approx((10.0 + 20.0) / 2));
  // Not every reference replayed: no claim about refusals at all.
  s[2].ref_checked = false;
  const GapSummary partial = summarize(s);
  CHECK_FALSE(partial.references_checked);
  CHECK(partial.reference_refused == 0);
  CHECK_FALSE(partial.gap_accepted_pct);
  // Every reference refused: no accepted gap, the count says why.
  for (auto& x : s) x.ref_checked = x.ref_refused = true;
  CHECK(summarize(s).reference_refused == 3);
  CHECK_FALSE(summarize(s).gap_accepted_pct);
}

TEST_CASE("suites name the official reference solver of every variant") {
  const auto m50 = suite_datasets("mvmoe50", "R");
  REQUIRE(m50.size() == 16);
  CHECK(m50[0].name == "CVRP50");
  CHECK(m50[0].data == "R/mvmoe/CVRP/cvrp50_uniform.pkl");
  CHECK(m50[0].reference == "R/mvmoe/CVRP/hgs_cvrp50_uniform.pkl");
  CHECK(m50[4].reference == "R/mvmoe/VRPTW/hgs_vrptw50_uniform.pkl");
  CHECK(m50[1].reference == "R/mvmoe/OVRP/or_tools_200s_ovrp50_uniform.pkl");
  CHECK(m50[15].reference == "R/mvmoe/OVRPBLTW/or_tools_200s_ovrpbltw50_uniform.pkl");
  CHECK(!m50[0].skip_if_missing);

  const auto m100 = suite_datasets("mvmoe100", "R");
  CHECK(m100[0].ref_name == "hgs");
  CHECK(m100[1].reference == "R/mvmoe/OVRP/lkh_ovrp100_uniform.pkl");
  CHECK(m100[3].reference == "R/mvmoe/VRPL/lkh_vrpl100_uniform.pkl");
  CHECK(m100[2].reference == "R/mvmoe/VRPB/or_tools_400s_vrpb100_uniform.pkl");
  CHECK(m100[4].ref_name == "hgs");
  CHECK(m100[4].skip_if_missing);

  const auto rf = suite_datasets("routefinder100", "R");
  REQUIRE(rf.size() == 24);
  CHECK(rf[23].data == "R/routefinder/ovrpmbltw/test/100.npz");
  CHECK(rf[23].reference == "R/routefinder/ovrpmbltw/test/100_sol_pyvrp.npz");

  const auto large = suite_datasets("large", "R");
  REQUIRE(large.size() == 18);
  CHECK(large[0].generated_size == 200);
  CHECK(large[2].generated_size == 1000);
  CHECK(large[0].generated_capacity == 50);

  CHECK_THROWS_WITH(suite_datasets("mvmoe5O", "R"), Catch::Contains("unknown suite 'mvmoe5O'") && Catch::Contains("mvmoe50"));
  CHECK_THROWS_WITH(suite_datasets("cvrplib-x", "/nonexistent"), Catch::Contains("/nonexistent/cvrplib-x/: no such folder"));
}

TEST_CASE("folder suites list their files in size order") {
  TempDir dir;
  std::system(("mkdir -p " + dir.file("cvrplib-x")).c_str());
  for (const char* f : {"X-n1001-k43.vrp", "X-n101-k25.vrp", "X-n200-k36.vrp", "X-n200-k36.sol"}) dir.write(std::string("cvrplib-x/") + f, "");
  const auto x = suite_datasets("cvrplib-x", dir.path());
  REQUIRE(x.size() == 3);
  CHECK(x[0].name == "X-n101-k25");
  CHECK(x[1].name == "X-n200-k36");
  CHECK(x[2].name == "X-n1001-k43");
  CHECK(x[1].reference == dir.file("cvrplib-x/X-n200-k36.sol"));
  CHECK(x[1].ref_name == "bks");
}

TEST_CASE("eval config: defaults, checks and chunk sizes") {
  ConfigSchema eval_schema;
  train::add_eval_keys(eval_schema);
  Config c(eval_schema);
  EvalConfig e = read_eval_config(c);
  CHECK(e.aug == 8);
  CHECK(e.chunk_instances(50) == (1 << 24) / (8 * 50 * 51));
  CHECK(e.chunk_instances(1000) == 2);
  e.batch_size = 5;
  CHECK(e.chunk_instances(1000) == 5);
  c.apply_override("eval.aug=4");
  CHECK_THROWS_WITH(read_eval_config(c), Catch::Contains("eval.aug") && Catch::Contains("1 or 8"));
  Config d(eval_schema);
  CHECK_THROWS_WITH(d.apply_override("eval.suite=mvmoe"), Catch::Contains("mvmoe50"));
  CHECK_THROWS_WITH(d.apply_override("eval.nmu=3"), Catch::Contains("eval.num"));
}

TEST_CASE("CVRPLib X instances are scaled by 1000 with their best-known cost in file units") {
  const BenchmarkSet b = read_cvrplib(data_file("cvrplib/X-n101-k25.vrp"), data_file("cvrplib/X-n101-k25.sol"), Protocol::Mvmoe);
  CHECK(b.instances.size == 100);
  CHECK(b.cost_scale == 1000.0);
  CHECK(b.cost_rounding_scale == 1000.0);
  CHECK(b.instances.capacity[0] == 206.0f);
  for (float v : b.instances.locs) CHECK((v >= 0.0f && v <= 1.0f));
  REQUIRE(b.references);
  CHECK(b.references->costs[0] == 27591.0);
  CHECK(b.references->tours[0].size() == 100 + 25);  // 26 routes, 25 separators
}

TEST_CASE("Solomon instances are scaled so that the depot closes at 3 or less") {
  const BenchmarkSet b = read_solomon(data_file("solomon/C101.txt"), "", Protocol::Mvmoe);
  const InstanceSet& s = b.instances;
  CHECK(s.size == 100);
  CHECK(s.variants[0].tw);
  // C101: depot due 1236, coordinates up to 95: scaler 1236 / 3 = 412.
  CHECK(b.cost_scale == Approx(412.0));
  CHECK(s.tw_end[0] == Approx(3.0f));
  CHECK(s.locs[0] == Approx(40.0 / 412.0));
  CHECK(s.service[1] == Approx(90.0 / 412.0));
  CHECK(s.tw_start[1] == Approx(912.0 / 412.0));
  CHECK(!b.references);
}

TEST_CASE("ReLD's LKH text sets give the instances and their LKH tours") {
  const BenchmarkSet b = read_lkh_text(data_file("reld/vrp200_test_lkh_first2.txt"), Protocol::Mvmoe);
  CHECK(b.instances.num == 2);
  CHECK(b.instances.size == 200);
  CHECK(b.instances.capacity[0] == 80.0f);
  REQUIRE(b.references);
  CHECK(b.references->num() == 2);
  CHECK(b.references->costs[0] > 10.0);
  int64_t customers = 0;
  for (int64_t c : b.references->tours[0]) customers += c != 0;
  CHECK(customers == 200);
  CHECK(is_lkh_text(data_file("reld/vrp200_test_lkh_first2.txt")));
  CHECK(!is_lkh_text(data_file("solomon/C101.txt")));

  TempDir dir;
  const std::string line = slurp(data_file("reld/vrp200_test_lkh_first2.txt")).substr(0, 2000);
  CHECK_THROWS_WITH(read_lkh_text(dir.write("cut.txt", line + "\n"), Protocol::Mvmoe),
                    Catch::Contains("cut.txt:1: the line ends before 'capacity'"));
  CHECK_THROWS_WITH(read_lkh_text(dir.write("flags.txt", "depot,0,0,customer,0.5,0.5,capacity,10,demand,1,cost,1.0,node_flag,2,1\n"),
                                  Protocol::Mvmoe),
                    Catch::Contains("not a permutation"));
}

TEST_CASE("eval.search: the methods of the registry, and one error naming the key for each bad setting") {
  ConfigSchema eval_schema;
  train::add_eval_keys(eval_schema);
  const EvalConfig plain = read_eval_config(Config(eval_schema));
  CHECK(!plain.searching());
  CHECK(plain.search_budget().empty());
  Config c(eval_schema);
  c.apply_override("eval.search.method=sgbs");
  c.apply_override("eval.search.beam=2");
  const EvalConfig e = read_eval_config(c);
  CHECK(e.search == train::SearchMethod::Sgbs);
  CHECK(e.search_beam == 2);
  CHECK(e.search_expansion == 4);
  CHECK(e.search_budget() == "beam 2, expansion 4");
  CHECK_THROWS_WITH(Config(eval_schema).apply_override("eval.search.method=beam"),
                    Catch::Contains("eval.search.method") && Catch::Contains("sgbs"));
  for (const char* bad : {"eval.search.beam=0", "eval.search.expansion=-1"}) {
    Config b = c;
    b.apply_override(bad);
    const std::string key = std::string(bad).substr(0, std::string(bad).find('='));
    CHECK_THROWS_WITH(read_eval_config(b), Catch::Contains("key '" + key + "'") && Catch::Contains("at least 1"));
  }
  Config sampling = c;
  sampling.apply_override("eval.decode=sampling");
  CHECK_THROWS_WITH(read_eval_config(sampling), Catch::Contains("eval.search.method") && Catch::Contains("eval.decode greedy"));
  for (const auto& name : train::search_method_names()) CHECK(train::search_method_name(train::parse_search_method(name)) == name);
  CHECK(train::search_method_names().front() == "none");
}

TEST_CASE("eval.search EAS: the methods' published defaults, the budget in words, and errors naming the key") {
  ConfigSchema eval_schema;
  train::add_eval_keys(eval_schema);
  Config c(eval_schema);
  c.apply_override("eval.search.method=eas-lay");
  const EvalConfig lay = read_eval_config(c);
  CHECK(lay.search_trains());
  CHECK(lay.search_iterations == 200);
  CHECK(lay.search_lambda == 0.013);
  CHECK(lay.search_lr == 0.0041);
  CHECK(lay.search_budget() == "200 iterations, lr 0.0041, lambda 0.013");
  Config loops = c;
  loops.apply_override("eval.search.method=sgbs-eas");
  loops.apply_override("eval.search.seconds=2.5");
  const EvalConfig both = read_eval_config(loops);
  CHECK(both.search_iterations == 28);
  CHECK(both.search_lambda == 0.01);
  CHECK(both.search_budget() == "28 loops or 2.5 s per instance, beam 4, expansion 4, lr 0.0041, lambda 0.01");
  Config set = c;
  set.apply_override("eval.search.iterations=0");
  set.apply_override("eval.search.lambda=0");
  CHECK(read_eval_config(set).search_iterations == 0);
  CHECK(read_eval_config(set).search_lambda == 0);
  CHECK(!read_eval_config(Config(eval_schema)).search_trains());
  for (const char* bad : {"eval.search.iterations=-1", "eval.search.seconds=-1", "eval.search.lr=0", "eval.search.lambda=-0.5"}) {
    Config b = c;
    b.apply_override(bad);
    const std::string key = std::string(bad).substr(0, std::string(bad).find('='));
    CHECK_THROWS_WITH(read_eval_config(b), Catch::Contains("key '" + key + "'"));
  }
}
