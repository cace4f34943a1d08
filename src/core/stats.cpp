#include "core/stats.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace nco {

double mean(const std::vector<double>& values) {
  if (values.empty()) return 0.0;
  double sum = 0.0;
  for (double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

double sample_std(const std::vector<double>& values) {
  if (values.size() < 2) return 0.0;
  const double m = mean(values);
  double ss = 0.0;
  for (double v : values) ss += (v - m) * (v - m);
  return std::sqrt(ss / static_cast<double>(values.size() - 1));
}

double quantile(std::vector<double> values, double p) {
  if (values.empty()) throw std::invalid_argument("quantile of no values");
  std::sort(values.begin(), values.end());
  const double h = p * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

namespace {

// SplitMix64: a small, well-mixed generator whose output is fixed by its definition, so a
// bootstrap seed gives the same interval with any compiler or standard library.
struct SplitMix64 {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n) without modulo bias (rejection of the incomplete last block).
  uint64_t below(uint64_t n) {
    const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    uint64_t x;
    do {
      x = next();
    } while (x >= limit);
    return x % n;
  }
};

double statistic(const std::vector<const std::vector<double>*>& strata) {
  double sum = 0.0;
  for (const auto* s : strata) sum += mean(*s);
  return sum / static_cast<double>(strata.size());
}

}  // namespace

BootstrapInterval paired_bootstrap(const PairedStrata& data, int64_t resamples, uint64_t seed, double level) {
  std::vector<const std::vector<double>*> strata;
  for (const auto& s : data.differences) {
    if (!s.empty()) strata.push_back(&s);
  }
  if (strata.empty()) throw std::invalid_argument("paired bootstrap: no paired differences");
  if (resamples < 1) throw std::invalid_argument("paired bootstrap: resamples must be at least 1");
  BootstrapInterval out;
  out.estimate = statistic(strata);
  out.resamples = resamples;
  SplitMix64 rng{seed};
  std::vector<double> stats;
  stats.reserve(static_cast<std::size_t>(resamples));
  for (int64_t b = 0; b < resamples; ++b) {
    double sum = 0.0;
    for (const auto* s : strata) {
      double stratum_sum = 0.0;
      for (std::size_t i = 0; i < s->size(); ++i) stratum_sum += (*s)[rng.below(s->size())];
      sum += stratum_sum / static_cast<double>(s->size());
    }
    stats.push_back(sum / static_cast<double>(strata.size()));
  }
  out.low = quantile(stats, (1.0 - level) / 2.0);
  out.high = quantile(stats, (1.0 + level) / 2.0);
  return out;
}

}  // namespace nco
