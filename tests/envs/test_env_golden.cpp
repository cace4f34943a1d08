// The environment against the official MVMoE envs (docs/PROTOCOLS.md §9): two deterministic
// policies on the first 3 instances of every N=50 file, as one batch, must give the official
// step counts, costs and node sequences.
#include <catch2/catch.hpp>

#include <torch/types.h>

#include "problem/dataset.h"
#include "envs/instance.h"
#include "support/golden_policies.h"
#include "support/temp_dir.h"

using namespace nco;
using namespace nco::test;

namespace {

struct GoldenRow {
  const char* variant;
  int64_t pomo;
  int64_t maxidx_steps;
  double maxidx_pomo0;
  double maxidx_best[3];
  int64_t nearest_steps;
  double nearest_pomo0;
  double nearest_best[3];
};

// Computed with the official envs (docs/PROTOCOLS.md §9).
const GoldenRow kGolden[] = {
    {"CVRP", 50, 58, 26.747530, {25.991890, 30.607309, 28.604692}, 58, 12.935078, {12.923698, 14.907608, 15.446892}},
    {"OVRP", 50, 58, 25.389992, {23.257957, 25.706627, 20.346521}, 58, 9.517426, {8.832743, 9.169419, 7.510591}},
    {"VRPB", 40, 55, 25.656338, {24.754662, 26.809036, 26.144972}, 55, 13.516261, {9.474360, 9.589953, 10.887923}},
    {"VRPL", 50, 61, 25.918995, {22.816256, 24.133694, 24.079100}, 58, 12.858652, {11.808108, 10.728496, 12.896770}},
    {"VRPTW", 50, 71, 27.439369, {25.185793, 25.515533, 28.473143}, 67, 20.571672, {18.384083, 17.656118, 16.362478}},
    {"OVRPTW", 50, 69, 20.958012, {19.778917, 17.777351, 21.151880}, 66, 12.552446, {10.842604, 11.264280, 10.915534}},
    {"OVRPB", 40, 55, 25.870825, {25.177176, 25.832031, 25.322954}, 55, 10.359602, {9.123639, 7.703992, 9.408783}},
    {"OVRPL", 50, 61, 21.901701, {21.875746, 22.557577, 20.125570}, 58, 9.847733, {9.536788, 9.551646, 7.957160}},
    {"VRPBL", 40, 61, 24.805368, {21.577572, 22.992395, 22.349113}, 57, 10.869679, {9.870060, 9.605418, 11.771205}},
    {"VRPBTW", 40, 71, 27.797850, {26.295023, 28.496181, 25.648516}, 69, 20.886251, {19.127048, 19.650921, 17.847052}},
    {"VRPLTW", 50, 69, 24.611731, {22.442745, 26.126350, 24.191860}, 67, 18.546072, {16.873055, 16.570341, 15.736523}},
    {"OVRPBL", 40, 62, 24.791639, {21.100094, 19.742682, 22.095411}, 56, 9.587448, {8.251380, 7.522649, 7.920409}},
    {"OVRPBTW", 40, 69, 21.697258, {20.068089, 21.895817, 17.499611}, 66, 10.763897, {9.810285, 11.706713, 11.234025}},
    {"OVRPLTW", 50, 69, 22.186249, {19.114738, 18.325977, 23.246685}, 67, 12.913386, {12.171009, 12.315441, 14.424160}},
    {"VRPBLTW", 40, 70, 26.224401, {24.060211, 29.965931, 30.397924}, 68, 16.437525, {15.534179, 20.810436, 23.220314}},
    {"OVRPBLTW", 40, 69, 22.008759, {19.654297, 17.833267, 17.508856}, 66, 13.290594, {12.366284, 10.197666, 11.498328}},
};

Instance first_three(const std::string& variant) {
  std::string low = variant;
  for (auto& c : low) c = static_cast<char>(std::tolower(c));
  LoadOptions o;
  o.num = 3;
  return Instance::from_set(load_instances(data_file("mvmoe/" + variant + "/" + low + "50_uniform.pkl"), o));
}

void check_run(const PolicyRun& run, int64_t steps, double pomo0, const double (&best)[3]) {
  CHECK(run.steps == steps);
  CHECK(run.cost[0][0].item<double>() == Approx(pomo0).margin(2e-5));
  const auto mins = std::get<0>(run.cost.min(1));
  for (int i = 0; i < 3; ++i) CHECK(mins[i].item<double>() == Approx(best[i]).margin(2e-5));
}

std::vector<int64_t> row(const torch::Tensor& actions) {
  const auto a = actions[0][0].contiguous();
  return std::vector<int64_t>(a.data_ptr<int64_t>(), a.data_ptr<int64_t>() + a.numel());
}

}  // namespace

TEST_CASE("maxidx and nearest policies match the official envs on all 16 variants") {
  for (const GoldenRow& g : kGolden) {
    DYNAMIC_SECTION(g.variant) {
      const Instance inst = first_three(g.variant);
      const PolicyRun maxidx = run_policy(inst, Policy::MaxIndex);
      CHECK(maxidx.cost.size(1) == g.pomo);
      check_run(maxidx, g.maxidx_steps, g.maxidx_pomo0, g.maxidx_best);
      check_run(run_policy(inst, Policy::Nearest), g.nearest_steps, g.nearest_pomo0, g.nearest_best);
    }
  }
}

TEST_CASE("nearest-policy node sequences equal the official ones") {
  CHECK(row(run_policy(first_three("VRPB"), Policy::Nearest).actions) ==
        std::vector<int64_t>{0,  1,  13, 3,  30, 2,  39, 42, 4,  12, 34, 48, 40, 20, 38, 21, 19, 5,  24,
                             25, 10, 15, 26, 43, 47, 27, 31, 14, 11, 16, 37, 9,  22, 28, 36, 18, 0,  8,
                             44, 23, 6,  46, 33, 0,  35, 7,  49, 17, 50, 45, 0,  29, 41, 32, 0});
  CHECK(row(run_policy(first_three("VRPTW"), Policy::Nearest).actions) ==
        std::vector<int64_t>{0,  1,  30, 0,  36, 37, 19, 0,  43, 22, 40, 12, 46, 0,  26, 6,  0,  31, 3,  0,
                             44, 47, 34, 0,  5,  13, 11, 20, 0,  7,  33, 18, 0,  24, 9,  10, 42, 27, 0,  41,
                             15, 29, 2,  25, 0,  23, 45, 17, 16, 0,  35, 50, 32, 48, 0,  8,  14, 39, 0,  21,
                             4,  0,  28, 38, 49, 0,  0});
  CHECK(row(run_policy(first_three("OVRPBLTW"), Policy::Nearest).actions) ==
        std::vector<int64_t>{0,  2,  50, 35, 5,  45, 18, 0,  19, 27, 25, 4,  37, 0,  20, 3,  0,  42, 10, 16,
                             39, 0,  47, 8,  34, 13, 17, 24, 0,  46, 49, 7,  31, 48, 21, 0,  38, 43, 36, 22,
                             0,  11, 28, 1,  0,  41, 30, 29, 0,  14, 44, 6,  0,  40, 9,  32, 0,  33, 23, 0,
                             12, 26, 0,  15, 0,  0});
}

TEST_CASE("x8 augmentation leaves the maxidx policy's best costs unchanged") {
  for (const char* variant : {"CVRP", "OVRPBLTW"}) {
    const Instance inst = first_three(variant);
    const auto plain = std::get<0>(run_policy(inst, Policy::MaxIndex).cost.min(1));
    const auto augmented = run_policy(augment8(inst), Policy::MaxIndex).cost;  // rows k*3 + i
    const auto per_aug = std::get<0>(augmented.min(1)).view({8, 3});
    for (int k = 0; k < 8; ++k) CHECK(torch::allclose(per_aug[k], plain, 0, 1e-5));
  }
}
