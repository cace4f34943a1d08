// SGBS against the official implementation (yd-kwon/SGBS, CVRP): the same weights (an nco POMO
// exported to the official layout), the same instances and x8 augmentation give the same final
// beams, tour for tour, and the same costs, bit for bit (tests/golden/sgbs/README.md).
#include <catch2/catch.hpp>

#include <torch/types.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "models/checkpoint.h"
#include "search/sgbs.h"
#include "support/models.h"

using namespace nco;
using json = nlohmann::json;

namespace {

std::string golden(const std::string& file) { return std::string(NCO_TEST_DATA_DIR) + "/../golden/sgbs/" + file; }

}  // namespace

TEST_CASE("SGBS keeps the official code's final beams on POMO CVRP50") {
  model::LoadedModel m = model::load_model(golden("pomo_cvrp50.pt"));
  m.model->eval();
  for (const char* file : {"cvrp50_beta4_gamma4.json", "cvrp50_beta3_gamma2.json"}) {
    DYNAMIC_SECTION(file) {
      std::ifstream in(golden(file));
      const json g = json::parse(in);
      const int64_t num = g["num"], offset = g["offset"], beta = g["beta"], gamma = g["gamma"];
      const Instance input = augment8(test::bundled("CVRP", num, offset));
      const search::SearchOutcome out = search::sgbs(*m.model, input, {beta, gamma}, {});
      const auto rewards = g["beam_reward"].get<std::vector<std::vector<double>>>();
      const auto tours = g["beam_tours"].get<std::vector<std::vector<std::vector<int64_t>>>>();
      REQUIRE(out.final_beam_cost.size(0) == static_cast<int64_t>(rewards.size()));
      REQUIRE(out.final_beam_cost.size(1) == beta);
      REQUIRE(out.final_beam_actions.size(2) == static_cast<int64_t>(tours[0][0].size()));
      int64_t tours_equal = 0, costs_equal = 0;
      for (int64_t r = 0; r < out.final_beam_cost.size(0); ++r) {
        for (int64_t j = 0; j < beta; ++j) {
          const auto row = out.final_beam_actions[r][j].contiguous();
          const std::vector<int64_t> ours(row.data_ptr<int64_t>(), row.data_ptr<int64_t>() + row.numel());
          tours_equal += ours == tours[static_cast<std::size_t>(r)][static_cast<std::size_t>(j)];
          // float32 costs, the official's negated: equal bit for bit.
          costs_equal += out.final_beam_cost[r][j].item<float>() ==
                         static_cast<float>(-rewards[static_cast<std::size_t>(r)][static_cast<std::size_t>(j)]);
        }
      }
      CHECK(tours_equal == out.final_beam_cost.numel());
      CHECK(costs_equal == out.final_beam_cost.numel());
      // The official score: the best final beam over the augmentations; nco's answer, the best
      // tour it saw, is never worse.
      const auto scores = g["score"].get<std::vector<double>>();
      const auto best_final = std::get<0>(out.final_cost.view({8, num}).min(0));
      const auto best = std::get<0>(out.cost.view({8, num}).min(0));
      for (int64_t i = 0; i < num; ++i) {
        CHECK(best_final[i].item<float>() == static_cast<float>(scores[static_cast<std::size_t>(i)]));
        CHECK(best[i].item<float>() <= best_final[i].item<float>());
      }
    }
  }
}
