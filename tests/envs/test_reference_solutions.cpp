// The published reference solutions replayed through our env, whole files (docs/PROTOCOLS.md §2.6):
// costs equal the stored ones, and the verdicts are those the official env gave (docs/PROTOCOLS.md §2.6). Needs the
// published data (NCO_SHARED_DIR); skips with a message without it.
#include <catch2/catch.hpp>

#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/strings.h"
#include "envs/checker.h"
#include "problem/dataset.h"
#include "support/skip.h"
#include "support/golden_policies.h"
#include "support/temp_dir.h"

using namespace nco;
using namespace nco::test;

namespace {

enum class Expect {
  AllFeasible,     ///< every reference tour is env-feasible
  BackhaulOnly,    ///< OR-Tools relaxes the backhaul load start: only backhaul-capacity violations
  TimeWindowOnly,  ///< integer-scaled solvers overshoot windows by a hair: only TW violations
};

struct ReferenceCase {
  const char* variant;
  int size;
  const char* solver;
  Expect expect;
  int first50_infeasible;  ///< the official env's count among the first 50 instances; -1: not counted
  double mean_reference;   ///< the mean cost of the official file
};

// docs/PROTOCOLS.md §1.1 (which reference per variant) and §2.6 (what the official env says of them);
// the means are the official files' own.
const ReferenceCase kCases[] = {
    {"CVRP", 50, "hgs", Expect::AllFeasible, 0, 10.3342},
    {"OVRP", 50, "or_tools_200s", Expect::AllFeasible, 0, 6.4982},
    {"VRPB", 50, "or_tools_200s", Expect::BackhaulOnly, 25, 8.0462},
    {"VRPL", 50, "or_tools_200s", Expect::AllFeasible, 0, 10.4949},
    {"VRPTW", 50, "hgs", Expect::TimeWindowOnly, 4, 14.5088},
    {"OVRPTW", 50, "or_tools_200s", Expect::TimeWindowOnly, 0, 8.6835},
    {"OVRPB", 50, "or_tools_200s", Expect::BackhaulOnly, 38, 5.7450},
    {"OVRPL", 50, "or_tools_200s", Expect::AllFeasible, 0, 6.4895},
    {"VRPBL", 50, "or_tools_200s", Expect::BackhaulOnly, 29, 8.0291},
    {"VRPBTW", 50, "or_tools_200s", Expect::BackhaulOnly, 50, 14.7711},
    {"VRPLTW", 50, "or_tools_200s", Expect::TimeWindowOnly, 0, 14.5977},
    {"OVRPBL", 50, "or_tools_200s", Expect::BackhaulOnly, -1, 5.7391},
    {"OVRPBTW", 50, "or_tools_200s", Expect::BackhaulOnly, 50, 8.6754},
    {"OVRPLTW", 50, "or_tools_200s", Expect::AllFeasible, 0, 8.6693},
    {"VRPBLTW", 50, "or_tools_200s", Expect::BackhaulOnly, 50, 14.6767},
    {"OVRPBLTW", 50, "or_tools_200s", Expect::BackhaulOnly, 50, 8.6731},
    {"CVRP", 100, "hgs", Expect::AllFeasible, 0, 15.5036},
    {"OVRP", 100, "lkh", Expect::AllFeasible, 0, 9.8277},
    {"VRPB", 100, "or_tools_400s", Expect::BackhaulOnly, -1, 11.8782},
    {"VRPL", 100, "lkh", Expect::AllFeasible, 0, 15.7708},
    {"OVRPB", 100, "or_tools_400s", Expect::BackhaulOnly, -1, 8.3652},
    {"OVRPL", 100, "or_tools_400s", Expect::AllFeasible, 0, 9.7900},
    {"VRPBL", 100, "or_tools_400s", Expect::BackhaulOnly, -1, 11.7904},
    {"OVRPBL", 100, "or_tools_400s", Expect::BackhaulOnly, -1, 8.3479},
};

bool have_shared_data() { return file_exists(shared_file("data/mvmoe/CVRP/cvrp50_uniform.pkl")); }
const std::string kNoSharedData = "the published data are not under " + shared_dir() + " (set NCO_SHARED_DIR)";

std::string dataset(const std::string& variant, int size, const std::string& prefix = "") {
  return shared_file("data/mvmoe/" + variant + "/" + prefix + to_lower(variant) + std::to_string(size) + "_uniform.pkl");
}

}  // namespace

TEST_CASE("reference tours of every published file replay at their stored cost with the documented verdicts") {
  if (!have_shared_data()) NCO_SKIP(Missing::Data, kNoSharedData);
  for (const ReferenceCase& c : kCases) {
    DYNAMIC_SECTION(c.variant << " N=" << c.size << " " << c.solver) {
      const InstanceSet set = load_instances(dataset(c.variant, c.size));
      const SolutionSet sols = load_solutions(dataset(c.variant, c.size, std::string(c.solver) + "_"));
      REQUIRE(set.num == 1000);
      const auto records = check_solutions(Instance::from_set(set), sols);
      double max_diff = 0, sum_ref = 0, max_tw_excess = 0;
      int first50 = 0;
      std::set<std::string> rules;
      for (const auto& r : records) {
        max_diff = std::max(max_diff, std::abs(r.cost - r.reference));
        sum_ref += r.reference;
        if (r.feasible) continue;
        rules.insert(r.rule);
        first50 += r.index < 50;
        max_tw_excess = std::max(max_tw_excess, r.excess);
      }
      CHECK(max_diff <= 4e-6);  // measured: 3.7e-6 (float32 round-off of the stored costs)
      CHECK(sum_ref / 1000 == Approx(c.mean_reference).margin(1e-4));
      if (c.first50_infeasible >= 0) CHECK(first50 == c.first50_infeasible);
      switch (c.expect) {
        case Expect::AllFeasible: CHECK(rules.empty()); break;
        case Expect::BackhaulOnly: CHECK(rules == std::set<std::string>{"backhaul_capacity"}); break;
        case Expect::TimeWindowOnly:
          for (const auto& rule : rules) CHECK((rule == "time_window" || rule == "tw_return"));
          CHECK(max_tw_excess <= 5e-4);  // HGS: up to 3.5e-4 on VRPTW (integer-scaled data)
          break;
      }
    }
  }
}

TEST_CASE("the HGS VRPTW references that break windows are the official env's four among the first 50") {
  if (!have_shared_data()) NCO_SKIP(Missing::Data, kNoSharedData);
  LoadOptions o;
  o.num = 50;
  const auto records = check_solutions(Instance::from_set(load_instances(dataset("VRPTW", 50), o)),
                                       load_solutions(dataset("VRPTW", 50, "hgs_"), 0, 50));
  std::vector<int64_t> bad;
  double worst = 0;
  for (const auto& r : records) {
    if (!r.feasible) bad.push_back(r.index), worst = std::max(worst, r.excess);
  }
  CHECK(bad == std::vector<int64_t>{5, 24, 30, 46});
  CHECK(worst == Approx(3.5e-4).margin(1e-5));  // "violate time windows by up to 3.5e-4"
}

TEST_CASE("normalised demands equal the official loader's (golden/instances.json)") {
  std::ifstream in(shared_file("golden/instances.json"));
  if (!in.good()) NCO_SKIP(Missing::Data, shared_file("golden/instances.json") + " not found");
  const auto golden = nlohmann::json::parse(in);
  for (const auto& v : protocol_variants(Protocol::Mvmoe)) {
    const auto& records = golden["variants"][v.name()]["instances"];
    LoadOptions o;
    o.num = static_cast<int64_t>(records.size());
    const Instance inst = Instance::from_set(load_instances(dataset(v.name(), 50), o));
    const auto demand = (inst.linehaul - inst.backhaul).slice(1, 1).contiguous();
    for (std::size_t i = 0; i < records.size(); ++i) {
      const auto want = records[i]["demand_normalized"].get<std::vector<double>>();
      for (std::size_t j = 0; j < want.size(); ++j) {
        REQUIRE(demand[static_cast<int64_t>(i)][static_cast<int64_t>(j)].item<float>() == static_cast<float>(want[j]));
      }
    }
  }
}

TEST_CASE("nearest policy on the N=100 files matches the official envs") {
  if (!have_shared_data()) NCO_SKIP(Missing::Data, kNoSharedData);
  struct Row {
    const char* variant;
    int64_t steps;
    double pomo0, best[3];
  };
  // The official env's golden check (docs/PROTOCOLS.md §9), N=100, first 3 instances.
  const Row rows[] = {{"CVRP", 112, 19.901442, {17.462543, 23.754732, 21.429083}},
                      {"OVRP", 112, 13.407564, {12.007606, 13.950320, 12.196020}},
                      {"VRPB", 109, 21.608727, {18.015068, 15.536325, 18.561878}},
                      {"VRPL", 113, 21.332666, {19.451756, 18.487629, 20.577402}},
                      {"OVRPB", 108, 15.496097, {13.964543, 13.458302, 13.604405}},
                      {"OVRPL", 113, 13.166496, {13.157240, 14.769503, 10.758306}},
                      {"VRPBL", 108, 16.162979, {14.658078, 16.964907, 15.214555}},
                      {"OVRPBL", 108, 14.101824, {11.695026, 12.911814, 11.699962}}};
  for (const Row& r : rows) {
    DYNAMIC_SECTION(r.variant) {
      LoadOptions o;
      o.num = 3;
      const PolicyRun run = run_policy(Instance::from_set(load_instances(dataset(r.variant, 100), o)), Policy::Nearest);
      CHECK(run.steps == r.steps);
      CHECK(run.cost[0][0].item<double>() == Approx(r.pomo0).margin(3e-5));
      const auto best = std::get<0>(run.cost.min(1));
      for (int i = 0; i < 3; ++i) CHECK(best[i].item<double>() == Approx(r.best[i]).margin(3e-5));
    }
  }
}
