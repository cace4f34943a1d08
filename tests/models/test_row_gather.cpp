// GatheredRows (models/row_gather.h), the factored decoder's per-step gather whose backward sums
// the steps' row gradients into one buffer: the same gradient, bit for bit, as gathering with
// embeddings_at and letting autograd add each step's dense gradient.
#include <catch2/catch.hpp>

#include <ATen/CPUGeneratorImpl.h>
#include <torch/types.h>

#include <cmath>
#include <tuple>

#include "models/blocks.h"
#include "models/row_gather.h"

using namespace nco;

namespace {

// A rollout of `steps` gathers from a table computed from a leaf (as the factored decoder's rows are
// computed from the encoder's output), each step's rows feeding a loss term; returns the leaf's
// gradient. Node draws repeat within a row (p = 9 > n1 in most cases), so a step adds several rows
// to one node. `exact`: a linear loss with small integer weights, so that every sum of the
// backward is an exact float and the order of the additions cannot show; otherwise tanh(rows)
// times normal weights, where only the order of the additions decides the bits.
at::Tensor rollout_gradient(const at::Tensor& leaf_values, bool buffered, int steps, uint64_t seed, bool direct_use = false,
                            bool exact = false) {
  auto leaf = leaf_values.clone().requires_grad_(true);
  const auto table = leaf * 1.5 + 0.25;
  const int64_t b = table.size(0), n1 = table.size(1), d = table.size(2), p = 9;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  const model::GatheredRows rows(table);
  at::Tensor loss = torch::zeros({}, torch::kFloat32);
  for (int s = 0; s < steps; ++s) {
    const auto nodes = torch::randint(n1, {b, p}, gen, torch::kLong);
    const auto gathered = buffered ? rows.at(nodes) : model::embeddings_at(table, nodes);
    if (exact) {
      loss = loss + (gathered * torch::randint(-3, 4, {b, p, d}, gen).to(torch::kFloat32)).sum();
    } else {
      loss = loss + (torch::tanh(gathered) * torch::randn({b, p, d}, gen)).sum();
    }
  }
  if (direct_use) loss = loss + (table * 2.0).sum();
  loss.backward();
  return leaf.grad();
}

}  // namespace

TEST_CASE("GatheredRows: the gradient of a rollout of gathers equals the dense path's bit for bit", "[row_gather]") {
  for (const auto& [b, n1, d, steps] : {std::tuple{1, 4, 3, 1}, std::tuple{3, 4, 5, 6}, std::tuple{4, 11, 128, 40}, std::tuple{2, 51, 16, 72}}) {
    CAPTURE(b, n1, d, steps);
    const auto values = torch::randn({b, n1, d}, at::make_generator<at::CPUGeneratorImpl>(7 + d));
    const auto dense = rollout_gradient(values, false, steps, 11 + steps);
    const auto buffered = rollout_gradient(values, true, steps, 11 + steps);
    REQUIRE(buffered.defined());
    CHECK(torch::equal(dense, buffered));
  }
}

TEST_CASE("GatheredRows: a table also used directly gets both gradients", "[row_gather]") {
  // The direct term's gradient and the gathers' reach the table by different nodes, so here the
  // order of the additions differs from the dense path's; the exact loss makes that invisible.
  const auto values = torch::randn({2, 5, 4}, at::make_generator<at::CPUGeneratorImpl>(3));
  const auto dense = rollout_gradient(values, false, 4, 5, true, true);
  const auto buffered = rollout_gradient(values, true, 4, 5, true, true);
  CHECK(torch::equal(dense, buffered));
  const auto only_direct = rollout_gradient(values, true, 0, 5, true, true);
  CHECK(torch::equal(only_direct, torch::full_like(only_direct, 3.0)));  // d(2 (1.5 x + 0.25))/dx
  CHECK_FALSE(torch::equal(buffered, only_direct));
}

TEST_CASE("GatheredRows: without a gradient it is the plain gather", "[row_gather]") {
  const auto table = torch::randn({3, 6, 8}, at::make_generator<at::CPUGeneratorImpl>(1));
  const auto nodes = torch::randint(6, {3, 10}, at::make_generator<at::CPUGeneratorImpl>(2), torch::kLong);
  const model::GatheredRows rows(table);
  CHECK(torch::equal(rows.at(nodes), model::embeddings_at(table, nodes)));
  {
    torch::NoGradGuard no_grad;
    const auto leaf = table.clone().requires_grad_(true);
    const model::GatheredRows inference(leaf * 2);
    const auto out = inference.at(nodes);
    CHECK_FALSE(out.requires_grad());
    CHECK(torch::equal(out, model::embeddings_at(leaf * 2, nodes)));
  }
}

TEST_CASE("add_gathered_rows: per-destination sums in index order, then one addition each", "[row_gather]") {
  // 1 + 2^-24 + 2^-24: summed into the buffer one by one the two halves of the last place vanish
  // (round to even); summed first they make one unit of it, which is what the dense path gives.
  auto gradient = torch::ones({2, 1});
  const float half_ulp = std::ldexp(1.0f, -24);
  const auto rows = torch::tensor({1, 1}, torch::kLong);
  const auto source = torch::full({2, 1}, half_ulp);
  model::detail::add_gathered_rows(gradient, rows, source);
  CHECK(gradient[0][0].item<float>() == 1.0f);
  CHECK(gradient[1][0].item<float>() == 1.0f + 2 * half_ulp);
  auto one_by_one = torch::ones({2, 1});
  one_by_one.index_add_(0, rows, source);
  CHECK(one_by_one[1][0].item<float>() == 1.0f);  // what adding straight into the buffer would give
}

TEST_CASE("add_gathered_rows: once-gathered and shared destinations together equal the dense gradient's addition",
          "[row_gather]") {
  // Rows 0 and 3 gathered several times (rollouts standing on the same node), the others once or
  // never: each destination must end as buffer + (its contributions summed in index order), the
  // dense path's index_add into zeros followed by one addition.
  auto gen = at::make_generator<at::CPUGeneratorImpl>(2468);
  const auto rows = torch::tensor({0, 3, 5, 0, 7, 3, 3, 1, 0, 6}, torch::kLong);
  const auto source = torch::randn({rows.numel(), 37}, gen);
  const auto start = torch::randn({9, 37}, gen);
  auto gradient = start.clone();
  model::detail::add_gathered_rows(gradient, rows, source);
  const auto dense = torch::zeros({9, 37}).index_add_(0, rows, source);
  CHECK(torch::equal(gradient, start + dense));
}
