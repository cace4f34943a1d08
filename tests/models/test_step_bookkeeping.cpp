// The decoding step's bookkeeping rewritten as plain loops (row_argmax, additive_mask,
// rows_all_true, EnvState::row_distances): each must be torch's expression exactly, including
// ties, NaN, -inf rows, empty and non-contiguous inputs.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>

#include <cmath>

#include "envs/env_state.h"
#include "models/blocks.h"
#include "models/row_argmax.h"

using namespace nco;

TEST_CASE("row_argmax is torch's argmax: the first of tied maxima, NaN the largest", "[models][fast]") {
  torch::manual_seed(21);
  for (const int64_t m : {1, 7, 8, 9, 16, 1001}) {
    DYNAMIC_SECTION("M = " << m) {
      // Few distinct values, so that ties are common; -inf as masked probabilities are not.
      auto x = torch::randint(0, 4, {3, 5, m}).to(torch::kFloat32);
      x.masked_fill_(torch::rand({3, 5, m}) < 0.3, -INFINITY);
      x[0][0].fill_(-INFINITY);  // a row of -inf: index 0
      if (m > 3) {
        x[0][1][2] = NAN;  // NaN wins, and the first NaN
        x[0][1][m - 1] = NAN;
      }
      x[1][2].fill_(2.0f);  // all tied
      CHECK(torch::equal(model::row_argmax(x), x.argmax(-1)));
      const auto strided = x.transpose(0, 1);  // not contiguous: torch's path, same answer
      CHECK(torch::equal(model::row_argmax(strided), strided.argmax(-1)));
    }
  }
  const auto probs = torch::softmax(torch::randn({2, 50, 101}), 2);
  CHECK(torch::equal(model::row_argmax(probs), probs.argmax(2)));
  const auto doubles = probs.to(torch::kDouble);
  CHECK(torch::equal(model::row_argmax(doubles), doubles.argmax(2)));
}

TEST_CASE("additive_mask is 0 where allowed and -inf elsewhere, bit for bit", "[models][fast]") {
  torch::manual_seed(22);
  const auto allowed = torch::rand({2, 9, 33}) > 0.4;
  const auto expected = torch::zeros({2, 9, 33}).masked_fill_(~allowed, -INFINITY);
  const auto mask = model::additive_mask(allowed);
  CHECK(torch::equal(mask, expected));
  CHECK_FALSE(torch::signbit(mask.masked_select(allowed)).any().item<bool>());  // +0, not -0
  const auto strided = allowed.transpose(1, 2);
  CHECK(torch::equal(model::additive_mask(strided), torch::zeros({2, 33, 9}).masked_fill_(~strided, -INFINITY)));
}

TEST_CASE("rows_all_true is all(-1), and row_distances the gathered rows of the distance matrix", "[envs][fast]") {
  torch::manual_seed(23);
  auto visited = torch::rand({3, 4, 17}) > 0.2;
  visited[0][0].fill_(true);
  visited[1][3].fill_(true);
  visited[2][1].fill_(false);
  CHECK(torch::equal(rows_all_true(visited), visited.all(-1)));
  CHECK(torch::equal(rows_all_true(visited.transpose(0, 1)), visited.transpose(0, 1).all(-1)));
  CHECK(torch::equal(rows_all_true(torch::ones({2, 0}, torch::kBool)), torch::ones({2}, torch::kBool)));

  EnvState s;
  s.B = 3;
  s.P = 5;
  s.N1 = 11;
  s.dist = torch::rand({3, 11, 11});
  s.current = torch::randint(0, 11, {3, 5});
  CHECK(torch::equal(s.row_distances(), s.dist.gather(1, s.current.unsqueeze(2).expand({3, 5, 11}))));
}
