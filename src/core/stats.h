// Statistics for reports: mean and spread over seeds, and the paired bootstrap that
// turns "row A beats row B" into a statement with an interval.
#pragma once

#include <cstdint>
#include <vector>

namespace nco {

double mean(const std::vector<double>& values);
/// Sample standard deviation (n - 1 in the denominator); 0 for fewer than two values.
double sample_std(const std::vector<double>& values);

/// The p-quantile (0..1) of `values` by linear interpolation between order statistics (the
/// "type 7" definition of R and numpy's default). Throws std::invalid_argument on no values.
double quantile(std::vector<double> values, double p);

/// Paired differences of one comparison, grouped in strata (one stratum per dataset): the
/// statistic is the mean over strata of the mean difference in each, i.e. exactly the
/// difference of the two rows' "average over datasets" columns when both average the same
/// instances.
struct PairedStrata {
  std::vector<std::vector<double>> differences;  ///< per stratum, one entry per paired instance
};

struct BootstrapInterval {
  double estimate = 0.0;  ///< the statistic on the data
  double low = 0.0, high = 0.0;
  int64_t resamples = 0;
};

/// Stratified percentile bootstrap: each resample draws, within every stratum independently, as
/// many differences as it holds, with replacement; the interval is the (1 - level) / 2 and
/// (1 + level) / 2 quantiles of the resampled statistic. Deterministic in `seed` on every
/// platform (its own generator and bounded draw, not the standard library's distributions).
/// Empty strata are ignored; throws std::invalid_argument if every stratum is empty.
BootstrapInterval paired_bootstrap(const PairedStrata& data, int64_t resamples, uint64_t seed, double level = 0.95);

}  // namespace nco
