// nco-analyze's instruments: the Gaussian similarity along a model's tour against a direct
// computation from the decoder's own tensors, the summary statistics against the matrix, the
// heatmap figure, and the share of hidden customers against hand-worked instances.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>

#include <cmath>

#include "core/atomic_file.h"
#include "problem/solutions.h"
#include "io/canvas.h"
#include "io/png.h"
#include "models/decoder.h"
#include "models/policy.h"
#include "support/models.h"
#include "support/temp_dir.h"
#include "support/toy.h"
#include "analysis/heatmap.h"
#include "analysis/mask_stats.h"
#include "analysis/similarity.h"

using namespace nco;

namespace {

std::shared_ptr<model::RoutingModelImpl> tiny(const std::string& backbone, const std::string& strategy, uint64_t seed = 7) {
  torch::manual_seed(seed);
  auto m = model::build_model(test::small(backbone, strategy));
  m->eval();
  return m;
}

// The similarity of two vectors the slow, obvious way (double precision).
double direct_similarity(const at::Tensor& a, const at::Tensor& b, double gamma) {
  const auto x = a.to(torch::kDouble).contiguous(), y = b.to(torch::kDouble).contiguous();
  double d2 = 0;
  for (int64_t k = 0; k < x.numel(); ++k) {
    const double d = x.data_ptr<double>()[k] - y.data_ptr<double>()[k];
    d2 += d * d;
  }
  return std::exp(-gamma * d2);
}

}  // namespace

TEST_CASE("gaussian_similarity: exp(-gamma |a - b|^2), 1 for a node compared with itself", "[analysis]") {
  torch::manual_seed(3);
  const auto nodes = torch::randn({2, 6, 16});
  auto state = torch::randn({2, 3, 16});
  state[1][2] = nodes[1][4];  // a state equal to node 4's embedding
  const auto s = train::gaussian_similarity(state, nodes, 0.05);
  REQUIRE(s.sizes() == torch::IntArrayRef({2, 3, 6}));
  for (int64_t b = 0; b < 2; ++b) {
    for (int64_t p = 0; p < 3; ++p) {
      for (int64_t i = 0; i < 6; ++i) CHECK(s[b][p][i].item<double>() == Approx(direct_similarity(state[b][p], nodes[b][i], 0.05)).epsilon(1e-6));
    }
  }
  CHECK(s[1][2][4].item<double>() == 1.0);
  CHECK((s > 0).all().item<bool>());
  CHECK((s <= 1).all().item<bool>());
}

TEST_CASE("similarity_matrix equals the decoder's state against H along the followed tour", "[analysis]") {
  for (const std::string strategy : {"pre", "fge", "carm"}) {
    DYNAMIC_SECTION(strategy) {
      auto m = tiny("mtpomo", strategy);
      const Instance one = test::bundled("VRPTW", 1);
      train::SimilarityOptions o;
      o.gamma = 2e-3;
      const train::SimilarityMatrix sm = train::similarity_matrix(*m, one, o);
      const int64_t n = one.size();
      REQUIRE(sm.n() == n);
      auto sorted = sm.customers;
      std::sort(sorted.begin(), sorted.end());
      for (int64_t i = 0; i < n; ++i) REQUIRE(sorted[static_cast<std::size_t>(i)] == i + 1);

      // The same tour replayed by teacher forcing (MTPOMO's trajectories are independent, so one
      // trajectory alone sees the same states), each step's state taken from the decoder.
      std::vector<int64_t> forced{0};
      forced.insert(forced.end(), sm.tour.begin(), sm.tour.end());
      torch::InferenceMode guard;
      m->light_decoder().record_state(true);
      std::vector<at::Tensor> states;
      std::vector<int64_t> chosen;
      model::RolloutOptions ro;
      ro.forced_actions = torch::tensor(forced, torch::kLong).view({1, 1, -1});
      ro.observe = [&](const Env&, const at::Tensor&, const at::Tensor& action) {
        states.push_back(m->light_decoder().last_state()[0][0].clone());
        chosen.push_back(action[0][0].item<int64_t>());
      };
      const auto replay = model::rollout(*m, one, ro);
      m->light_decoder().record_state(false);
      CHECK(replay.cost[0][0].item<double>() == Approx(sm.cost).epsilon(1e-6));
      const at::Tensor h = m->node_embeddings()[0];

      for (int64_t j = 0; j < n; ++j) CHECK(std::isnan(sm.at(0, j)));  // the forced POMO start has no state
      int64_t row = 1;
      for (std::size_t k = 0; k < chosen.size(); ++k) {
        if (chosen[k] == 0) continue;  // depot returns are dropped
        REQUIRE(row < n);
        REQUIRE(chosen[k] == sm.customers[static_cast<std::size_t>(row)]);
        for (int64_t j = 0; j < n; ++j) {
          INFO("row " << row << " column " << j);
          if (j < row) {
            CHECK(std::isnan(sm.at(row, j)));  // visited
          } else {
            CHECK(sm.at(row, j) == Approx(direct_similarity(states[k], h[sm.customers[static_cast<std::size_t>(j)]], 2e-3)).epsilon(1e-5));
          }
        }
        ++row;
      }
      CHECK(row == n);
    }
  }
}

TEST_CASE("similarity_statistics agree with the matrix of the same tour", "[analysis]") {
  auto m = tiny("reld", "fge");
  const Instance instances = test::bundled("CVRP", 3);
  train::SimilarityOptions o;
  const auto stats = train::similarity_statistics(*m, instances, o);
  REQUIRE(stats.size() == 3);
  for (int64_t i = 0; i < 3; ++i) {
    const auto sm = train::similarity_matrix(*m, instances.slice(i, i + 1), o);
    const auto& st = stats[static_cast<std::size_t>(i)];
    double unvisited = 0, chosen = 0, rank = 0;
    for (int64_t r = 1; r < sm.n(); ++r) {
      double row_sum = 0;
      int64_t above = 0;
      for (int64_t c = r; c < sm.n(); ++c) {
        row_sum += sm.at(r, c);
        above += sm.at(r, c) > sm.at(r, r);
      }
      unvisited += row_sum / static_cast<double>(sm.n() - r);
      chosen += sm.at(r, r);
      rank += static_cast<double>(above + 1);
    }
    const double steps = static_cast<double>(sm.n() - 1);
    CHECK(st.steps == sm.n() - 1);
    CHECK(st.cost == Approx(sm.cost).epsilon(1e-9));
    CHECK(st.unvisited == Approx(unvisited / steps).epsilon(1e-6));
    CHECK(st.chosen == Approx(chosen / steps).epsilon(1e-6));
    CHECK(st.chosen_rank == Approx(rank / steps).epsilon(1e-9));
    CHECK(st.chosen_rank_fraction >= 0.0);
    CHECK(st.chosen_rank_fraction <= 1.0);
    // CVRP: the unvisited customers are the feasible ones and the hidden ones (over capacity).
    CHECK(st.feasible > 0.0);
  }
}

TEST_CASE("the heatmap PNG: one panel per model, visited entries white, darker where more similar", "[analysis]") {
  train::SimilarityMatrix a;
  a.customers = {3, 1, 2};
  const double nan = std::nan("");
  a.values = {nan, nan, nan, nan, 0.9, 0.2, nan, nan, 0.5};
  train::SimilarityMatrix b = a;
  b.values[4] = 0.1;
  const RgbImage img = train::similarity_heatmap({{"PRE", &a}, {"FGE", &b}}, "CAPTION");
  test::TempDir dir;
  write_png(dir.file("h.png"), img);
  const RgbImage back = decode_png(read_file(dir.file("h.png")), "h.png");
  REQUIRE(back.width == img.width);
  REQUIRE(back.height == img.height);
  CHECK(back.pixels == img.pixels);
  // Locate panel A's cells: the first non-white pixel column of the figure's cell area.
  const auto pixel = [&](int64_t x, int64_t y) {
    const auto* p = img.pixels.data() + (y * img.width + x) * 3;
    return Rgb{p[0], p[1], p[2]};
  };
  const auto luminance = [](Rgb c) { return 0.299 * c.r + 0.587 * c.g + 0.114 * c.b; };
  // 24 px margin, title 14 + 10; cells of 420 / 3 = 140 px (clamped to 16).
  const int64_t left = 24, top = 24 + 24, cell = 16;
  const auto centre = [&](int64_t r, int64_t c) { return pixel(left + c * cell + cell / 2, top + r * cell + cell / 2); };
  const Rgb visited = centre(1, 0), high = centre(1, 1), low = centre(1, 2), mid = centre(2, 2);
  CHECK((visited.r == 255 && visited.g == 255 && visited.b == 255));
  CHECK(luminance(high) < luminance(mid));
  CHECK(luminance(mid) < luminance(low));
}

TEST_CASE("PNG: what is written decodes to the same pixels, and damage is reported", "[analysis]") {
  RgbImage img(5, 3, 10, 20, 30);
  img.pixels[7] = 200;
  std::string bytes = encode_png(img);
  CHECK(bytes.substr(1, 3) == "PNG");
  CHECK(decode_png(bytes, "x.png").pixels == img.pixels);
  bytes[bytes.size() / 2] ^= 0x10;
  CHECK_THROWS_WITH(decode_png(bytes, "x.png"), Catch::Contains("x.png"));
  CHECK_THROWS_WITH(decode_png("not a png", "y.png"), Catch::Contains("y.png: not a PNG"));
  CHECK_THROWS(encode_png(RgbImage()));
}

TEST_CASE("masks: the share of unvisited customers the mask hides, worked by hand", "[analysis]") {
  // CVRP on a line, capacity 10: customer 1 delivers 4, 2 delivers 7, 3 delivers 5.
  test::Toy toy;
  toy.variant = Variant::parse("CVRP");
  toy.nodes = {{0, 0}, {0.1f, 0, 4}, {0.2f, 0, 7}, {0.3f, 0, 5}};
  const Instance inst = test::make_instance(toy);
  // Tour 1 | 2 | 3. The states and their unvisited (hidden) customers:
  //   depot, full:      {1, 2, 3} (none)     0
  //   at 1, 6 left:     {2, 3}    (2: 7 > 6) 1/2
  //   depot, refilled:  {2, 3}    (none)     0
  //   at 2, 3 left:     {3}       (3: 5 > 3) 1
  //   depot:            {3}       (none)     0
  //   at 3: no unvisited customer, not counted.
  SolutionSet sols;
  sols.costs = {0};
  sols.tours = {{1, 0, 2, 0, 3}};
  sols.source = "toy solutions";
  const auto report = train::mask_statistics(inst, train::tour_rows(sols));
  REQUIRE(report.instances.size() == 1);
  const auto& s = report.instances[0];
  CHECK(s.states == 5);
  CHECK(s.hidden_fraction == Approx((0 + 0.5 + 0 + 1 + 0) / 5.0));
  CHECK(s.unvisited == Approx((3 + 2 + 2 + 1 + 1) / 5.0));
  CHECK(s.hidden == Approx(2 / 5.0));
  REQUIRE(report.rules == std::vector<std::string>{"capacity"});
  CHECK(s.rule_fraction[0] == Approx(s.hidden_fraction));

  // With time windows: customer 3 closes at 0.35 and customer 1 takes 0.1 to serve, so from
  // customer 1 (time 0.2) customer 3 is late too (arrival 0.4). The states become
  //   depot 0;  at 1: {2 capacity, 3 time_window} 2/2;  depot 0;  at 2 (time 0.2): {3 capacity} 1;  depot 0.
  test::Toy tw = toy;
  tw.variant = Variant::parse("VRPTW");
  for (auto& node : tw.nodes) node.tw_end = 3.0f;
  tw.nodes[3].tw_end = 0.35f;
  tw.nodes[1].service = 0.1f;
  const auto tw_report = train::mask_statistics(test::make_instance(tw), train::tour_rows(sols));
  const auto& t = tw_report.instances[0];
  CHECK(t.states == 5);
  CHECK(t.hidden_fraction == Approx(2 / 5.0));
  const auto rule = [&](const std::string& name) {
    const auto at = std::find(tw_report.rules.begin(), tw_report.rules.end(), name);
    REQUIRE(at != tw_report.rules.end());
    return t.rule_fraction[static_cast<std::size_t>(at - tw_report.rules.begin())];
  };
  CHECK(rule("capacity") == Approx((0.5 + 1) / 5.0));
  CHECK(rule("time_window") == Approx(0.5 / 5.0));
  CHECK(rule("tw_return") == 0.0);
  CHECK_THROWS_WITH(train::mask_statistics(inst, torch::zeros({2, 4}, torch::kLong)), Catch::Contains("2 tours for 1 instances"));
  CHECK_THROWS_WITH(train::mask_statistics(inst, torch::full({1, 3}, 9, torch::kLong)), Catch::Contains("outside 0..3"));
}

TEST_CASE("masks along a model's tours: PRE's and FGE's tours are replayed through the same rules", "[analysis]") {
  auto m = tiny("mtpomo", "fge");
  const Instance instances = test::bundled("VRPTW", 2);
  const auto tours = train::best_greedy_tours(*m, instances, EnvOptions{});
  REQUIRE(tours.size(0) == 2);
  const auto report = train::mask_statistics(instances, tours);
  for (const auto& s : report.instances) {
    CHECK(s.states >= instances.size());  // at least one state per customer chosen
    CHECK(s.hidden_fraction >= 0.0);
    CHECK(s.hidden_fraction <= 1.0);
  }
  CHECK(std::find(report.rules.begin(), report.rules.end(), "time_window") != report.rules.end());
}
