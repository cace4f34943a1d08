#include "models/row_sampler.h"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <ATen/core/MT19937RNGEngine.h>
#include <ATen/record_function.h>

#include "models/kernels/sampler_scan.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <vector>

namespace nco::model {

namespace {

// LibTorch's Exp(1) draw on the CPU, step by step: a 64-bit word from two engine outputs (the
// first the high half), its low 53 bits as a double u in [0, 1), then -1 / lambda * log(1 - u) in
// double, rounded to the tensor's float.
constexpr double kMantissaScale = 1.0 / static_cast<double>(uint64_t{1} << std::numeric_limits<double>::digits);

inline float exponential_draw(uint64_t mantissa_bits) {
  const double lambda = 1.0;
  const double u = static_cast<double>(mantissa_bits) * kMantissaScale;
  return static_cast<float>(-1.0 / lambda * std::log(1.0 - u));
}

// A copy of a generator's Mersenne twister, read in bulk: the outputs that as many calls of the
// engine would return, and afterwards the engine's state as those calls would leave it. The
// engine decrements its count of outputs left on every call and refills its 624 words (the
// standard MT19937 recurrence, in place and in order) when the count reaches 0, so a block of
// outputs is the stored words (tempered by the caller), without a test per output.
class EngineStream {
 public:
  explicit EngineStream(const at::mt19937& engine) : data_(engine.data()) {}

  // The state words behind the next n outputs, untempered (the scan tempers them, vectorised).
  void take_words(uint32_t* out, int64_t n) {
    while (n > 0) {
      int64_t available = data_.left_ - 1;
      if (available <= 0) {
        refill();
        available = kWords;
      }
      const int64_t k = n < available ? n : available;
      std::memcpy(out, data_.state_.data() + data_.next_, static_cast<std::size_t>(k) * sizeof(uint32_t));
      data_.next_ += static_cast<uint32_t>(k);
      data_.left_ -= static_cast<int>(k);
      out += k;
      n -= k;
    }
  }

  at::mt19937 engine() const {
    at::mt19937 e;
    e.set_data(data_);
    return e;
  }

 private:
  static constexpr int kWords = 624, kShift = 397;

  // The next 624 words; the call that triggers a refill returns word 0, so the count stands at
  // 625 before it (624 after, as the engine leaves it).
  void refill() {
    uint32_t* mt = data_.state_.data();
    const auto twist = [](uint32_t upper, uint32_t lower, uint32_t far) {
      const uint32_t y = (upper & 0x80000000u) | (lower & 0x7fffffffu);
      return far ^ (y >> 1) ^ ((y & 1u) ? 0x9908b0dfu : 0u);
    };
    int i = 0;
    for (; i < kWords - kShift; ++i) mt[i] = twist(mt[i], mt[i + 1], mt[i + kShift]);
    for (; i < kWords - 1; ++i) mt[i] = twist(mt[i], mt[i + 1], mt[i + kShift - kWords]);
    mt[kWords - 1] = twist(mt[kWords - 1], mt[0], mt[kShift - 1]);
    data_.left_ = kWords + 1;
    data_.next_ = 0;
  }

  at::mt19937_data_pod data_;
};

// How far apart the approximate quotient (kernels::approximate_exponential) and the exact float one can be,
// relative: the approximation's 1.7e-6, the float rounding of q and of the quotient (2^-24 each),
// rounded up 4x. A larger margin only means more exact evaluations, never another result.
constexpr double kQuotientMargin = 1e-5;
// Beyond these the float quotients may be subnormal or infinite, outside the relative bound:
// such rows are drawn element by element.
constexpr double kSmallestFilteredMax = 1e-30, kLargestFilteredMax = 1e30;

enum class RowOutcome { Drawn, Invalid };

// The exact draw: the first index of the largest p / q (the first NaN if a quotient is one, as
// torch's argmax), skipping the logarithm where it cannot matter: 0 / q is +0 for every q > 0,
// i.e. for every draw but bits == 0 (q = -0, a NaN quotient that argmax would pick).
int64_t draw_row_exact(const float* p, const uint64_t* bits, int64_t m) {
  bool nan = false;
  float best = 0.0f;
  int64_t index = 0;
  for (int64_t j = 0; j < m && !nan; ++j) {
    const float quotient = (p[j] == 0.0f && bits[j] != 0) ? 0.0f : p[j] / exponential_draw(bits[j]);
    if (quotient != quotient) {
      nan = true;
      index = j;
    } else if (j == 0 || quotient > best) {
      best = quotient;
      index = j;
    }
  }
  return index;
}

// One row from its draws' bits. Approximate quotients first (kernels::ScanRow); only those within
// the margin of the largest can be the exact argmax (every exact maximum is among them), and only
// those get the exact quotient, usually one or two per row.
RowOutcome draw_row(kernels::ScanRow scan_row, const float* p, const uint32_t* words, uint64_t* bits, double* approx,
                    int64_t m, int64_t& index) {
  const kernels::RowScan scan = scan_row(p, words, bits, approx, m);
  if (!scan.valid || !scan.positive) return RowOutcome::Invalid;
  if (scan.zero_draw || scan.largest < kSmallestFilteredMax || scan.largest > kLargestFilteredMax) {
    index = draw_row_exact(p, bits, m);
    return RowOutcome::Drawn;
  }
  const double threshold = scan.largest * (1.0 - kQuotientMargin) / (1.0 + kQuotientMargin);
  float best = -1.0f;
  for (int64_t j = 0; j < m; ++j) {
    if (approx[j] < threshold) continue;
    const float quotient = p[j] / exponential_draw(bits[j]);
    if (quotient > best) {
      best = quotient;
      index = j;
    }
  }
  return RowOutcome::Drawn;
}

RowDraw torch_draw(const at::Tensor& probs, c10::optional<at::Generator> gen) {
  RowDraw draw;
  draw.index = at::multinomial(probs, 1, false, gen);
  draw.drew_zero = probs.gather(1, draw.index).eq(0).any().item<bool>();
  return draw;
}

RowDraw own_draw(const at::Tensor& probs, c10::optional<at::Generator> gen, kernels::ScanRow scan) {
  if (probs.dim() != 2 || probs.scalar_type() != at::kFloat || !probs.is_contiguous() || probs.size(1) == 0 ||
      probs.device().type() != at::kCPU) {
    return torch_draw(probs, gen);
  }
  auto* generator = at::get_generator_or_default<at::CPUGeneratorImpl>(gen, at::detail::getDefaultCPUGenerator());
  const int64_t rows = probs.size(0), m = probs.size(1);
  RowDraw draw;
  draw.index = at::empty({rows, 1}, probs.options().dtype(at::kLong));
  int64_t* index = draw.index.data_ptr<int64_t>();
  const float* data = probs.data_ptr<float>();
  std::vector<uint32_t> words(2 * m);
  std::vector<uint64_t> bits(m);
  std::vector<double> approx(m);
  {
    const std::lock_guard<std::mutex> lock(generator->mutex_);
    // A copy of the engine, committed only if every row is valid: an invalid input leaves the
    // generator untouched for torch to raise its own error from.
    EngineStream stream(generator->engine());
    bool valid = true;
    for (int64_t r = 0; r < rows && valid; ++r) {
      stream.take_words(words.data(), 2 * m);
      const float* row = data + r * m;
      valid = draw_row(scan, row, words.data(), bits.data(), approx.data(), m, index[r]) == RowOutcome::Drawn;
      if (valid) draw.drew_zero |= row[index[r]] == 0.0f;
    }
    if (valid) {
      generator->set_engine(stream.engine());
      return draw;
    }
  }
  return torch_draw(probs, gen);
}

// Rows of random probabilities with zeros (masked nodes) in varied proportions, one row with a
// single positive entry and one with tiny ones, at decoding widths from 1 to 1001.
bool probe_matches() {
  const at::NoGradGuard no_grad;
  auto data_gen = at::make_generator<at::CPUGeneratorImpl>(97531);
  for (const int64_t m : {1, 2, 7, 51, 101, 1001}) {
    const int64_t rows = 40;
    auto probs = at::softmax(at::randn({rows, m}, data_gen) * 3, 1);
    probs.masked_fill_(at::rand({rows, m}, data_gen) < 0.6, 0.0);
    probs.select(1, 0).fill_(1e-3);  // every row keeps a positive entry
    probs[1].zero_();
    probs[1][m - 1] = 1.0;
    probs[2].mul_(1e-30);
    for (const uint64_t seed : {1ULL, 2025ULL, 123456789ULL}) {
      auto ours = at::make_generator<at::CPUGeneratorImpl>(seed);
      auto theirs = at::make_generator<at::CPUGeneratorImpl>(seed);
      for (int repeat = 0; repeat < 3; ++repeat) {  // across the engine's 624-output refills
        const auto a = own_draw(probs, ours, kernels::sampler_scan()).index;
        const auto b = at::multinomial(probs, 1, false, theirs);
        if (!at::equal(a, b)) return false;
      }
      if (ours.get<at::CPUGeneratorImpl>()->random() != theirs.get<at::CPUGeneratorImpl>()->random()) return false;
    }
  }
  return true;
}

}  // namespace

bool row_sampler_matches_torch() {
  static const bool matches = kernels::sampler_scan() != nullptr && probe_matches();
  return matches;
}

RowDraw sample_rows(const at::Tensor& probs, c10::optional<at::Generator> gen) {
  const kernels::ScanRow scan = kernels::sampler_scan();
  if (scan == nullptr || !row_sampler_matches_torch()) return torch_draw(probs, gen);
  // Seen by the dispatcher's observers as an operator of its own (nco-bench's profile: sampling).
  RECORD_FUNCTION("nco::sample_rows", std::vector<c10::IValue>({probs}));
  return own_draw(probs, gen, scan);
}

RowDraw detail::sample_rows_with(const at::Tensor& probs, c10::optional<at::Generator> gen, kernels::ScanRow scan) {
  return own_draw(probs, gen, scan);
}

}  // namespace nco::model
