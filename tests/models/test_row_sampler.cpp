// The one-pass sampler (models/row_sampler.h) against torch::multinomial: the same draws and the
// generator left in the same state, over decoding widths, masks, generator refills, the default
// generator, and inputs it hands to torch (other layouts, types, invalid rows).
#include <catch2/catch.hpp>

#include <ATen/CPUGeneratorImpl.h>
#include <torch/types.h>

#include "models/kernels/cpu_isa.h"
#include "models/kernels/sampler_scan.h"
#include "models/row_sampler.h"

#include <algorithm>
#include <cmath>
#include <vector>

using namespace nco;

namespace {

at::Generator generator(uint64_t seed) { return at::make_generator<at::CPUGeneratorImpl>(seed); }

// Probabilities as a decoding step has them: a softmax over the allowed nodes, zeros elsewhere.
at::Tensor masked_probs(int64_t rows, int64_t m, double masked_share, uint64_t seed) {
  auto gen = generator(seed);
  const auto allowed = torch::rand({rows, m}, gen) >= masked_share;
  allowed.select(1, m - 1).fill_(true);  // every row keeps one allowed node
  auto logits = (torch::randn({rows, m}, gen) * 2).masked_fill(allowed.logical_not(), -INFINITY);
  return torch::softmax(logits, 1);
}

// The next outputs of both generators agree: the sampler advanced its generator as torch did.
void check_same_state(at::Generator& a, at::Generator& b) {
  CHECK(torch::equal(torch::rand({700}, a), torch::rand({700}, b)));
}

}  // namespace

TEST_CASE("sample_rows draws torch::multinomial's indices and leaves the generator where torch does", "[models][fast]") {
  // This build's LibTorch (Debian's, no MKL) draws as the sampler does; a failing probe would
  // silently route every draw to torch, so it is a failure here, not a skip. Under
  // NCO_ISA=portable the sampler is torch's draw by design (and the checks below still hold).
  if (model::kernels::active_isa() == model::kernels::Isa::Portable) {
    CHECK_FALSE(model::row_sampler_matches_torch());
  } else {
    REQUIRE(model::row_sampler_matches_torch());
  }
  for (const int64_t m : {1, 2, 8, 51, 101, 1001}) {
    for (const double masked : {0.0, 0.5, 0.95}) {
      DYNAMIC_SECTION("M = " << m << ", masked share " << masked) {
        const auto probs = masked_probs(3 * 50, m, masked, 17 + m);
        auto ours = generator(4242), theirs = generator(4242);
        // Enough rows and repeats that the engine refills its 624 outputs many times mid-row.
        for (int repeat = 0; repeat < 4; ++repeat) {
          const auto draw = model::sample_rows(probs, ours);
          const auto expected = torch::multinomial(probs, 1, false, theirs);
          REQUIRE(torch::equal(draw.index, expected));
          CHECK(draw.drew_zero == probs.gather(1, expected).eq(0).any().item<bool>());
          CHECK_FALSE(draw.drew_zero);
        }
        check_same_state(ours, theirs);
      }
    }
  }
}

TEST_CASE("every instruction set's first pass gives torch's draws", "[models][fast]") {
  using model::kernels::Isa;
  // The portable build has no scan (torch draws there). This machine runs both vector units
  // (AVX-512 F + DQ); on a CPU without one, that one is absent by design.
  CHECK(model::kernels::sampler_scan(Isa::Portable) == nullptr);
  const Isa widest = model::kernels::cpu_isa();
  for (const Isa isa : {Isa::Avx2, Isa::Avx512}) {
    if (static_cast<int>(isa) > static_cast<int>(widest)) continue;
    DYNAMIC_SECTION(model::kernels::isa_name(isa)) {
      const auto scan = model::kernels::sampler_scan(isa);
      REQUIRE(scan != nullptr);
      for (const int64_t m : {1, 9, 51, 1001}) {
        const auto probs = masked_probs(2 * 64, m, 0.5, 3 + m);
        auto ours = generator(77), theirs = generator(77);
        for (int repeat = 0; repeat < 3; ++repeat) {
          REQUIRE(torch::equal(model::detail::sample_rows_with(probs, ours, scan).index,
                               torch::multinomial(probs, 1, false, theirs)));
        }
        check_same_state(ours, theirs);
      }
      // The approximate quotients within the stated bound of the exact ones, lane by lane.
      const int64_t m = 203;  // not a multiple of any vector width
      const auto p = masked_probs(1, m, 0.3, 6).contiguous();
      auto gen = generator(12);
      // Random state words; the scan tempers them into the draws' bits.
      const auto raw = torch::randint(0, int64_t{1} << 32, {2 * m}, gen, torch::kLong);
      std::vector<uint32_t> words(2 * m);
      std::vector<uint64_t> bits(m);
      std::vector<double> approx(m);
      for (int64_t j = 0; j < 2 * m; ++j) words[j] = static_cast<uint32_t>(raw[j].item<int64_t>());
      const auto row = scan(p.data_ptr<float>(), words.data(), bits.data(), approx.data(), m);
      CHECK(row.valid);
      CHECK(row.positive);
      CHECK_FALSE(row.zero_draw);
      double largest = 0.0;
      for (int64_t j = 0; j < m; ++j) {
        const double v = p[0][j].item<float>();
        const long double u = static_cast<long double>(bits[j]) / static_cast<long double>(1ULL << 53);
        const double exact = static_cast<double>(v / -std::log1p(-u));
        if (v == 0) {
          CHECK(approx[j] == 0.0);
        } else {
          CHECK(std::fabs(approx[j] / exact - 1) <= 1.7e-6 + 1e-12);
        }
        largest = std::max(largest, approx[j]);
      }
      CHECK(row.largest == largest);
    }
  }
}

TEST_CASE("sample_rows on rows of tiny, subnormal and huge values: the element-by-element path, same draws", "[models][fast]") {
  auto probs = masked_probs(60, 101, 0.5, 31);
  probs.slice(0, 0, 20).mul_(1e-30);   // largest quotients below the filter's range
  probs.slice(0, 20, 40).mul_(1e-40);  // subnormal probabilities
  probs.slice(0, 40, 60).mul_(1e35);   // finite, quotients up to float overflow
  auto ours = generator(8), theirs = generator(8);
  for (int repeat = 0; repeat < 3; ++repeat) {
    CHECK(torch::equal(model::sample_rows(probs, ours).index, torch::multinomial(probs, 1, false, theirs)));
  }
  check_same_state(ours, theirs);
}

TEST_CASE("the filter's approximation of -log(1 - u) is within its stated relative error", "[models][fast]") {
  // Its bound, 1.7e-6, is the series' truncation at s = 1/3 (row_sampler.cpp); the reference is
  // long double log1p. Both branches, their meeting point u = 1/2, and the extremes.
  std::vector<uint64_t> bits = {1, 2, 3, 1ULL << 20, (1ULL << 52) - 1, 1ULL << 52, (1ULL << 52) + 1, (1ULL << 53) - 1,
                                (1ULL << 53) - 2, 3ULL << 51, (3ULL << 51) + 1};
  auto gen = generator(5);
  const auto random = torch::randint(1, int64_t{1} << 53, {20000}, gen, torch::kLong);
  for (int64_t i = 0; i < random.size(0); ++i) bits.push_back(static_cast<uint64_t>(random[i].item<int64_t>()));
  double worst = 0.0;
  for (const uint64_t b : bits) {
    const long double u = static_cast<long double>(b) / static_cast<long double>(1ULL << 53);
    const long double exact = -std::log1p(-u);
    const double approx = model::kernels::approximate_exponential(b);
    worst = std::max(worst, static_cast<double>(std::fabs((approx - exact) / exact)));
  }
  CHECK(worst <= 1.7e-6);
  CHECK(worst > 1e-7);  // the bound is the truncation's, reached near s = 1/3, not round-off
}

TEST_CASE("sample_rows with the default generator follows torch::manual_seed", "[models][fast]") {
  const auto probs = masked_probs(64, 51, 0.4, 5);
  torch::manual_seed(99);
  const auto ours = model::sample_rows(probs, c10::nullopt).index;
  const auto ours_next = torch::rand({10});
  torch::manual_seed(99);
  const auto expected = torch::multinomial(probs, 1, false);
  const auto expected_next = torch::rand({10});
  CHECK(torch::equal(ours, expected));
  CHECK(torch::equal(ours_next, expected_next));
}

TEST_CASE("sample_rows hands other inputs to torch, and invalid rows raise torch's error untouched", "[models][fast]") {
  const auto probs = masked_probs(20, 30, 0.3, 8);
  SECTION("other layouts and types: torch's own draw") {
    const auto strided = probs.t().contiguous().t();  // same values, column-major
    REQUIRE_FALSE(strided.is_contiguous());
    auto a = generator(3), b = generator(3);
    CHECK(torch::equal(model::sample_rows(strided, a).index, torch::multinomial(strided, 1, false, b)));
    const auto doubles = probs.to(torch::kDouble);
    CHECK(torch::equal(model::sample_rows(doubles, a).index, torch::multinomial(doubles, 1, false, b)));
    check_same_state(a, b);
  }
  SECTION("a negative, NaN, infinite or all-zero row: torch's error, the generator as torch leaves it") {
    for (const float bad : {-0.1f, NAN, INFINITY, 0.0f}) {
      auto broken = probs.clone();
      if (bad == 0.0f) {
        broken[7].zero_();
      } else {
        broken[7][3] = bad;
      }
      auto a = generator(11), b = generator(11);
      CHECK_THROWS_AS(model::sample_rows(broken, a), c10::Error);
      CHECK_THROWS_AS(torch::multinomial(broken, 1, false, b), c10::Error);
      check_same_state(a, b);
    }
  }
}
