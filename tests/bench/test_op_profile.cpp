// The profile's bookkeeping: operators into categories, tables subtracted and summed, and a live
// profiler seeing the operators that ran.
#include <catch2/catch.hpp>

#include <torch/types.h>

#include <algorithm>
#include <chrono>
#include <numeric>
#include <utility>

#include "bench/flop_counter.h"
#include "bench/op_categories.h"
#include "bench/op_profiler.h"

using namespace nco::train;

TEST_CASE("op_category: the products are exactly what the FLOP counter counts, and the rest go by what the operator does") {
  for (const char* op : {"aten::mm", "aten::bmm", "aten::addmm", "aten::baddbmm_", "nco::batched_matmul", "nco::blocked_glimpse",
                         "nco::fast_glimpse", "nco::fused_pointer", "nco::fast_pointer"}) {
    INFO(op);
    CHECK(counted_as_product(op));
    CHECK(op_category(op) == "products");
  }
  CHECK_FALSE(counted_as_product("aten::matmul"));  // a composite: its mm or bmm is what is counted
  const std::pair<const char*, const char*> expected[] = {
      {"aten::matmul", "elementwise"},
      {"aten::_softmax", "softmax_norm"},
      {"aten::_softmax_backward_data", "softmax_norm"},
      {"aten::native_batch_norm_backward", "softmax_norm"},
      {"aten::exponential_", "sampling"},
      {"aten::argmax", "sampling"},
      {"nco::sample_rows", "sampling"},
      {"aten::copy_", "memory"},
      {"aten::gather", "memory"},
      {"aten::select", "views"},
      {"aten::as_strided", "views"},
      {"autograd::engine::evaluate_function: BmmBackward0", "autograd"},
      {"aten::tanh", "elementwise"},
      {"aten::sum", "elementwise"},
  };
  for (const auto& [op, category] : expected) {
    INFO(op);
    CHECK(op_category(op) == category);
  }
}

TEST_CASE("by_category sums every operator into one category, in the fixed order") {
  const std::vector<OpTime> ops = {{"aten::mm", 3, 0.5}, {"aten::bmm", 2, 0.25}, {"aten::select", 1000, 0.125}, {"aten::tanh", 4, 0.0625}};
  const auto cats = by_category(ops);
  REQUIRE(cats.size() == kOpCategories.size());
  for (std::size_t i = 0; i < cats.size(); ++i) CHECK(cats[i].category == kOpCategories[i]);
  CHECK(cats[0].self_seconds == 0.75);
  CHECK(cats[0].calls == 5);
  const double total = std::accumulate(cats.begin(), cats.end(), 0.0, [](double a, const CategoryTime& c) { return a + c.self_seconds; });
  CHECK(total == 0.9375);  // binary fractions: exact
}

TEST_CASE("combine_profiles: the difference of two tables is what ran between them") {
  const std::vector<OpTime> before = {{"aten::mm", 3, 0.5}, {"aten::add", 1, 0.25}};
  const std::vector<OpTime> after = {{"aten::mm", 5, 1.5}, {"aten::add", 1, 0.25}, {"aten::tanh", 2, 0.75}};
  const auto diff = combine_profiles(after, before, -1);
  REQUIRE(diff.size() == 2);  // aten::add did not run in between: dropped
  CHECK(diff[0].name == "aten::mm");  // largest self time first
  CHECK(diff[0].calls == 2);
  CHECK(diff[0].self_seconds == 1.0);
  CHECK(diff[1].name == "aten::tanh");
  const auto sum = combine_profiles(diff, before, +1);
  REQUIRE(sum.size() == 3);
  CHECK(sum[0].self_seconds == 1.5);
}

TEST_CASE("OpProfiler sees each operator call of the code under it, and its self time within the wall time") {
  const auto a = torch::rand({64, 64});
  std::vector<OpTime> table;
  const auto start = std::chrono::steady_clock::now();
  {
    const OpProfiler profiler;
    for (int i = 0; i < 5; ++i) (void)torch::mm(a, a);
    (void)torch::softmax(a, 1);
    table = profiler.table();
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto mm = std::find_if(table.begin(), table.end(), [](const OpTime& o) { return o.name == "aten::mm"; });
  REQUIRE(mm != table.end());
  CHECK(mm->calls == 5);
  double total = 0;
  for (const auto& o : table) total += o.self_seconds;
  CHECK(total > 0);
  CHECK(total <= wall);
  const auto cats = by_category(table);
  CHECK(cats[0].calls == 5);
  CHECK(cats[1].calls >= 1);  // the softmax
}
