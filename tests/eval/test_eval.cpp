// The evaluator: with the official weights it reproduces the official Tester's per-instance best
// scores (no augmentation and x8); gaps are right end to end on instances whose optimum is known
// by brute force; benchmark sets are scaled as their references are; bad input is refused.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "problem/benchmark_files.h"
#include "envs/checker.h"
#include "problem/dataset.h"
#include "problem/mvmoe_files.h"
#include "models/checkpoint.h"
#include "support/models.h"
#include "eval/evaluator.h"
#include "train/trainer.h"
#include "runtime/thread_layout.h"

using namespace nco;
using namespace nco::train;
using namespace nco::test;
using json = nlohmann::json;

namespace {

std::string golden_dir(const std::string& model) { return std::string(NCO_TEST_DATA_DIR) + "/../golden/" + model + "/"; }

DatasetSpec bundled_spec(const std::string& variant) {
  std::string low = variant;
  for (auto& ch : low) ch = static_cast<char>(std::tolower(ch));
  DatasetSpec d;
  d.name = variant + "50";
  d.data = data_file("mvmoe/" + variant + "/" + low + "50_uniform.pkl");
  d.reference = data_file("mvmoe/" + variant + "/or_tools_200s_" + low + "50_uniform.pkl");
  d.ref_name = "or_tools_200s";
  d.variant = Variant::parse(variant);
  return d;
}

// The optimum of a small CVRP instance by enumeration: every customer order, every way of
// cutting it into routes, closed routes within capacity (float64 lengths).
double brute_force_cvrp(const InstanceSet& s, int64_t b) {
  const int64_t n = s.size;
  auto loc = [&](int64_t j) {
    const std::size_t k = s.node_index(b, j);
    return std::pair<double, double>{s.locs[2 * k], s.locs[2 * k + 1]};
  };
  auto dist = [&](int64_t i, int64_t j) {
    const auto [xi, yi] = loc(i);
    const auto [xj, yj] = loc(j);
    return std::hypot(xi - xj, yi - yj);
  };
  std::vector<int64_t> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 1);
  double best = INFINITY;
  do {
    for (int64_t cuts = 0; cuts < (1 << (n - 1)); ++cuts) {
      double cost = 0, load = 0;
      int64_t prev = 0;
      bool ok = true;
      for (int64_t k = 0; k < n && ok; ++k) {
        const int64_t c = order[static_cast<std::size_t>(k)];
        if (k > 0 && (cuts >> (k - 1) & 1)) {
          cost += dist(prev, 0);
          prev = 0;
          load = 0;
        }
        load += s.linehaul[s.node_index(b, c)];
        ok = load <= s.capacity[static_cast<std::size_t>(b)];
        cost += dist(prev, c);
        prev = c;
      }
      if (ok) best = std::min(best, cost + dist(prev, 0));
    }
  } while (std::next_permutation(order.begin(), order.end()));
  return best;
}

InstanceSet random_cvrp(int64_t num, int64_t size, int64_t capacity, unsigned seed) {
  InstanceSet s = InstanceSet::neutral(Protocol::Mvmoe, num, size);
  std::srand(seed);
  for (auto& v : s.locs) v = static_cast<float>(std::rand() % 1000) / 1000.0f;
  for (int64_t b = 0; b < num; ++b) {
    s.capacity[static_cast<std::size_t>(b)] = static_cast<float>(capacity);
    for (int64_t j = 1; j <= size; ++j) s.linehaul[s.node_index(b, j)] = static_cast<float>(1 + std::rand() % 9);
  }
  return s;
}

std::shared_ptr<model::RoutingModelImpl> small_model(const std::string& backbone, const std::string& strategy = "pre") {
  torch::manual_seed(7);
  return model::build_model(small(backbone, strategy));
}

}  // namespace

TEST_CASE("with the official weights the evaluator reproduces the official per-instance best scores") {
  const std::pair<const char*, const char*> models[] = {
      {"mtpomo", "mtpomo"}, {"mvmoe4e", "mvmoe"}, {"reld_mtl", "reld"}, {"mvmoe4el", "mvmoe_light"}};
  for (const auto& [dir, backbone] : models) {
    const model::LoadedModel m = model::load_official(golden_dir(dir) + "weights.pt", backbone);
    std::ifstream in(golden_dir(dir) + "cases.json");
    const json cases = json::parse(in);
    for (const auto& [variant, record] : cases["variants"].items()) {
      DYNAMIC_SECTION(dir << " " << variant) {
        EvalConfig config;
        config.num = 4;
        config.seed = 1234;  // the golden cases seed torch with 1234 before each rollout (MVMoE-L's draws)
        for (const int64_t aug : {1, 8}) {
          config.aug = aug;
          const LoadedDataset ds = load_dataset(bundled_spec(variant), Protocol::Mvmoe, config);
          REQUIRE(config.chunk_instances(50) >= 4);  // one batch of 4, as the golden cases decode them
          const DatasetResult r = evaluate(*m.model, ds, config);
          REQUIRE(r.scores.size() == 4);
          for (std::size_t i = 0; i < 4; ++i) {
            INFO("aug " << aug << " instance " << i);
            const double want = aug == 1 ? record["greedy"]["best_score"][i].get<double>()
                                         : record["aug8"]["best_score_aug"][i].get<double>();
            CHECK(r.scores[i].obj == Approx(want).margin(2e-6));
            if (aug == 8) {
              const double identity = record["aug8"]["best_score_per_aug"][i][0].get<double>();
              CHECK(r.scores[i].obj_noaug == Approx(identity).margin(2e-6));
            }
            REQUIRE(r.scores[i].ref);
            CHECK(r.scores[i].index == static_cast<int64_t>(i));
          }
        }
      }
    }
  }
}

TEST_CASE("gaps end to end on CVRP instances whose optimum is known by brute force") {
  TempDir dir;
  InstanceSet set = random_cvrp(6, 5, 12, 3);
  set.source = dir.file("cvrp5.pkl");
  SolutionSet refs;
  std::vector<double> optimum;
  for (int64_t b = 0; b < set.num; ++b) {
    optimum.push_back(brute_force_cvrp(set, b));
    refs.costs.push_back(optimum.back());
    refs.tours.push_back({1, 2, 3, 4, 5});  // tours are not read by the evaluator
  }
  refs.costs[4] = std::nan("");  // an unusable reference: counted, excluded
  save_instances(dir.file("cvrp5.pkl"), set);
  write_file_atomic(dir.file("opt_cvrp5.pkl"), write_mvmoe_solutions(refs));

  DatasetSpec spec;
  spec.name = "cvrp5";
  spec.data = dir.file("cvrp5.pkl");
  spec.reference = dir.file("opt_cvrp5.pkl");
  spec.variant = Variant::parse("CVRP");
  EvalConfig config;
  config.batch_size = 4;  // two chunks
  const auto m = small_model("mtpomo");
  const LoadedDataset ds = load_dataset(spec, Protocol::Mvmoe, config);
  const DatasetResult r = evaluate(*m, ds, config);
  REQUIRE(r.scores.size() == 6);
  double gap_sum = 0.0;
  for (std::size_t i = 0; i < 6; ++i) {
    INFO("instance " << i);
    // No feasible tour beats the optimum, and x8 can only improve on the identity transform.
    CHECK(r.scores[i].obj >= optimum[i] - 1e-5);
    CHECK(r.scores[i].obj <= r.scores[i].obj_noaug);
    if (i == 4) {
      CHECK(!r.scores[i].ref);
      continue;
    }
    REQUIRE(r.scores[i].ref);
    CHECK(*r.scores[i].ref == refs.costs[i]);
    gap_sum += (r.scores[i].obj - refs.costs[i]) / refs.costs[i] * 100.0;
  }
  const GapSummary g = summarize(r.scores);
  CHECK(g.reference_missing == 1);
  CHECK(*g.gap_pct == Approx(gap_sum / 5.0).epsilon(1e-12));
  CHECK(*g.gap_pct >= -1e-4);

  // With two customers every tour is optimal up to direction: the gap must be 0.
  InstanceSet two = random_cvrp(3, 2, 9, 11);
  SolutionSet two_refs;
  for (int64_t b = 0; b < two.num; ++b) {
    two_refs.costs.push_back(brute_force_cvrp(two, b));
    two_refs.tours.push_back({1, 2});
  }
  save_instances(dir.file("cvrp2.pkl"), two);
  write_file_atomic(dir.file("opt_cvrp2.pkl"), write_mvmoe_solutions(two_refs));
  spec.data = dir.file("cvrp2.pkl");
  spec.reference = dir.file("opt_cvrp2.pkl");
  const DatasetResult r2 = evaluate(*m, load_dataset(spec, Protocol::Mvmoe, config), config);
  CHECK(std::abs(*summarize(r2.scores).gap_pct) < 1e-4);
}

TEST_CASE("CVRPLib costs are integer sums of rounded edges in file units, and LKH tours replay at their cost") {
  EvalConfig config;
  const auto m = small_model("mtpomo");
  DatasetSpec x;
  x.name = "X-n101-k25";
  x.data = data_file("cvrplib/X-n101-k25.vrp");
  x.reference = data_file("cvrplib/X-n101-k25.sol");
  const LoadedDataset ds = load_dataset(x, Protocol::Mvmoe, config);
  const DatasetResult r = evaluate(*m, ds, config);
  REQUIRE(r.scores.size() == 1);
  CHECK(*r.scores[0].ref == 27591.0);
  CHECK(r.scores[0].obj > 27591.0);
  CHECK(std::abs(r.scores[0].obj - std::round(r.scores[0].obj)) < 0.02);  // float32 at ~30 x 1000

  // The best-known tour replayed under the same rounding costs exactly the BKS.
  CheckOptions co;
  co.cost_rounding_scale = 1000.0;
  const auto bks = check_solutions(ds.instances, *ds.references, co);
  CHECK(bks[0].feasible);
  CHECK(bks[0].cost * 1000.0 == Approx(27591.0).margin(0.02));

  DatasetSpec lkh;
  lkh.name = "CVRP200-lkh";
  lkh.data = data_file("reld/vrp200_test_lkh_first2.txt");
  const LoadedDataset l = load_dataset(lkh, Protocol::Mvmoe, config);
  const auto replay = check_solutions(l.instances, *l.references);
  for (const auto& rec : replay) {
    CHECK(rec.feasible);
    CHECK(rec.cost == Approx(rec.reference).margin(1e-4));
  }
}

TEST_CASE("generated sets are reproducible from the seed and sliced by offset") {
  DatasetSpec g;
  g.name = "CVRP200";
  g.variant = Variant::parse("CVRP");
  g.generated_size = 200;
  g.generated_capacity = 50;
  EvalConfig config;
  config.generated_num = 3;
  const LoadedDataset a = load_dataset(g, Protocol::Mvmoe, config);
  CHECK(a.instances.batch() == 3);
  CHECK(a.instances.capacity[0].item<float>() == 50.0f);
  config.offset = 1;
  config.num = 2;
  const LoadedDataset b = load_dataset(g, Protocol::Mvmoe, config);
  CHECK(b.first_index == 1);
  CHECK(torch::equal(b.instances.locs, a.instances.locs.slice(0, 1, 3)));
}

TEST_CASE("evaluation refuses bad input with errors that name the file") {
  EvalConfig config;
  DatasetSpec spec = bundled_spec("CVRP");
  spec.data = "/nonexistent/cvrp50_uniform.pkl";
  CHECK_THROWS_WITH(load_dataset(spec, Protocol::Mvmoe, config), Catch::Contains("/nonexistent/cvrp50_uniform.pkl: no such file"));

  spec = bundled_spec("CVRP");
  spec.reference = "/nonexistent/ref.pkl";
  CHECK_THROWS_WITH(load_dataset(spec, Protocol::Mvmoe, config), Catch::Contains("/nonexistent/ref.pkl: no such file"));

  // A reference file with another number of records than the instance file.
  TempDir dir;
  SolutionSet short_refs = load_solutions(bundled_spec("CVRP").reference, 0, 7);
  write_file_atomic(dir.file("short.pkl"), write_mvmoe_solutions(short_refs));
  spec = bundled_spec("CVRP");
  spec.reference = dir.file("short.pkl");
  CHECK_THROWS_WITH(load_dataset(spec, Protocol::Mvmoe, config),
                    Catch::Contains("short.pkl: 7 reference solutions for the 20 instances"));

  spec = bundled_spec("CVRP");
  config.offset = 20;
  CHECK_THROWS_WITH(load_dataset(spec, Protocol::Mvmoe, config), Catch::Contains("past the end"));
  config.offset = 0;

  // An .pkl set under the RouteFinder protocol, and a format nobody knows.
  CHECK_THROWS_WITH(load_dataset(bundled_spec("CVRP"), Protocol::RouteFinder, config), Catch::Contains("MVMoE-protocol"));
  spec.data = dir.write("cvrp.csv", "1,2\n");
  CHECK_THROWS_WITH(load_dataset(spec, Protocol::Mvmoe, config), Catch::Contains("unknown instance file format"));

  // An instance with NaN coordinates.
  InstanceSet bad = random_cvrp(2, 5, 12, 1);
  bad.locs[8] = std::nanf("");
  write_file_atomic(dir.file("nan_cvrp5.pkl"), write_mvmoe_instances(bad));
  spec.data = dir.file("nan_cvrp5.pkl");
  spec.reference.clear();
  CHECK_THROWS_WITH(load_dataset(spec, Protocol::Mvmoe, config), Catch::Contains("nan_cvrp5.pkl") && Catch::Contains("record 0: node 4") && Catch::Contains("not finite"));

  // A checkpoint of another backbone.
  CHECK_THROWS_WITH(model::load_official(golden_dir("mtpomo") + "checkpoint_official.pt", "mvmoe"),
                    Catch::Contains("checkpoint_official.pt"));
}

TEST_CASE("eval.improve: the classical solver's tours are never worse than the decoded ones") {
  const model::LoadedModel m = model::load_official(golden_dir("mtpomo") + "weights.pt", "mtpomo");
  for (const char* variant : {"CVRP", "VRPBTW", "OVRPLTW"}) {
    DYNAMIC_SECTION(variant) {
      EvalConfig config;
      config.num = 6;
      config.improve_iterations = 300;
      const LoadedDataset ds = load_dataset(bundled_spec(variant), Protocol::Mvmoe, config);
      const DatasetResult r = evaluate(*m.model, ds, config);  // throws if a tour fails the env
      int64_t better = 0;
      for (const auto& s : r.scores) {
        REQUIRE(s.obj_improved);
        CHECK(*s.obj_improved <= s.obj);
        better += *s.obj_improved < s.obj - 1e-6;
      }
      CHECK(better >= 3);  // a 2-layer test model leaves plenty to improve
      const GapSummary g = summarize(r.scores);
      REQUIRE(g.gap_improved_pct);
      CHECK(*g.gap_improved_pct < *g.gap_pct);
    }
  }
}

TEST_CASE("eval.decode sampling: reproducible for a seed, and greedy in the zero-temperature limit") {
  const model::LoadedModel m = model::load_official(golden_dir("mtpomo") + "weights.pt", "mtpomo");
  EvalConfig greedy;
  greedy.num = 4;
  const LoadedDataset ds = load_dataset(bundled_spec("VRPTW"), Protocol::Mvmoe, greedy);
  const DatasetResult g = evaluate(*m.model, ds, greedy);
  EvalConfig sampling = greedy;
  sampling.decode = EvalConfig::Decode::Sampling;
  sampling.samples = 3;
  sampling.seed = 5;
  const DatasetResult a = evaluate(*m.model, ds, sampling);
  const DatasetResult b = evaluate(*m.model, ds, sampling);
  sampling.seed = 6;
  const DatasetResult c = evaluate(*m.model, ds, sampling);
  sampling.temperature = 1e-4;
  const DatasetResult cold = evaluate(*m.model, ds, sampling);
  int64_t reseeded_differ = 0;
  for (std::size_t i = 0; i < g.scores.size(); ++i) {
    CHECK(a.scores[i].obj == b.scores[i].obj);
    reseeded_differ += a.scores[i].obj != c.scores[i].obj;
    CHECK(cold.scores[i].obj == Approx(g.scores[i].obj).margin(1e-6));
  }
  CHECK(reseeded_differ > 0);
}

TEST_CASE("a generated set written to a file reads back as the very instances the suite generates") {
  TempDir dir;
  EvalConfig config;
  config.num = 3;
  config.seed = 2024;
  for (const char* name : {"VRPB", "VRPTW"}) {
    DatasetSpec generated;
    generated.name = name;
    generated.variant = Variant::parse(name);
    generated.generated_size = 200;
    generated.generated_capacity = 50;
    const LoadedDataset g = load_dataset(generated, Protocol::Mvmoe, config);
    const std::string file = dir.file(std::string(name) + ".pkl");
    // What nco-gen writes: the .pkl layout holds demands in capacity units.
    InstanceSet set = g.instances.to_set(Instance::DemandUnits::Capacity);
    save_instances(file, set);
    DatasetSpec from_file;
    from_file.name = name;
    from_file.data = file;
    from_file.variant = generated.variant;
    const LoadedDataset f = load_dataset(from_file, Protocol::Mvmoe, config);
    for (const auto& [a, b] : {std::pair{g.instances.locs, f.instances.locs}, {g.instances.linehaul, f.instances.linehaul},
                               {g.instances.backhaul, f.instances.backhaul}, {g.instances.tw_end, f.instances.tw_end},
                               {g.instances.service, f.instances.service}, {g.instances.route_limit, f.instances.route_limit}}) {
      CHECK(torch::equal(a, b));
    }
  }
}

TEST_CASE("eval.search sgbs: never worse than greedy x8, the same for 1 and 2 cores, and the weights unchanged") {
  const model::LoadedModel m = model::load_official(golden_dir("mtpomo") + "weights.pt", "mtpomo");
  const std::string before = weights_digest(*m.model);
  EvalConfig greedy;
  greedy.num = 4;
  greedy.threads = 1;
  const LoadedDataset ds = load_dataset(bundled_spec("OVRPBTW"), Protocol::Mvmoe, greedy);
  const DatasetResult g = evaluate(*m.model, ds, greedy);
  EvalConfig search = greedy;
  search.search = SearchMethod::Sgbs;
  search.search_beam = 2;
  search.search_expansion = 3;
  const DatasetResult one = evaluate(*m.model, ds, search);
  search.threads = 2;
  const DatasetResult two = evaluate(*m.model, ds, search);
  int64_t better = 0;
  for (std::size_t i = 0; i < g.scores.size(); ++i) {
    REQUIRE(one.scores[i].obj_greedy);
    CHECK(*one.scores[i].obj_greedy == g.scores[i].obj);  // the search's own greedy rollout is greedy x8's
    CHECK(one.scores[i].obj <= g.scores[i].obj);
    CHECK(one.scores[i].obj_noaug <= g.scores[i].obj_noaug);
    better += one.scores[i].obj < g.scores[i].obj;
    CHECK(two.scores[i].obj == one.scores[i].obj);
    CHECK(two.scores[i].obj_greedy == one.scores[i].obj_greedy);
  }
  CHECK(better > 0);
  const GapSummary s = summarize(one.scores);
  REQUIRE(s.gap_greedy_pct);
  CHECK(*s.gap_pct < *s.gap_greedy_pct);
  CHECK(weights_digest(*m.model) == before);
}

TEST_CASE("eval.search eas-lay, eas-emb, sgbs-eas: never worse than greedy x8, the same for 1 and 2 cores, weights unchanged") {
  // nco-eval's workers are single-threaded; so are these (with two OpenMP threads per worker on a
  // busy 2-core machine, EAS's small products spend 10x longer waiting than computing).
  train::use_single_threaded_kernels();
  const model::LoadedModel m = model::load_official(golden_dir("mtpomo") + "weights.pt", "mtpomo");
  const std::string before = weights_digest(*m.model);
  EvalConfig greedy;
  greedy.num = 2;
  greedy.threads = 1;
  const LoadedDataset ds = load_dataset(bundled_spec("VRPTW"), Protocol::Mvmoe, greedy);
  const DatasetResult g = evaluate(*m.model, ds, greedy);
  for (const SearchMethod method : {SearchMethod::EasLay, SearchMethod::EasEmb, SearchMethod::SgbsEas}) {
    DYNAMIC_SECTION(search_method_name(method)) {
      EvalConfig search = greedy;
      search.search = method;
      search.search_iterations = method == SearchMethod::SgbsEas ? 1 : 2;
      search.search_lambda = method == SearchMethod::SgbsEas ? 0.01 : 0.013;
      const DatasetResult one = evaluate(*m.model, ds, search);
      CHECK(one.search_iterations == search.search_iterations);
      // The row streams make the cut irrelevant (tests/search/test_eas.cpp checks every method's
      // rows); one method is enough to check that the evaluator hands them over so.
      search.threads = method == SearchMethod::EasLay ? 2 : 1;
      const DatasetResult two = evaluate(*m.model, ds, search);
      for (std::size_t i = 0; i < g.scores.size(); ++i) {
        REQUIRE(one.scores[i].obj_greedy);
        CHECK(*one.scores[i].obj_greedy == g.scores[i].obj);
        CHECK(one.scores[i].obj <= g.scores[i].obj);
        CHECK(two.scores[i].obj == one.scores[i].obj);
      }
      CHECK(weights_digest(*m.model) == before);
    }
  }
  SECTION("with 0 iterations EAS is greedy x8") {
    EvalConfig none = greedy;
    none.search = SearchMethod::EasLay;
    none.search_iterations = 0;
    const DatasetResult zero = evaluate(*m.model, ds, none);
    for (std::size_t i = 0; i < g.scores.size(); ++i) CHECK(zero.scores[i].obj == g.scores[i].obj);
  }
}
