// RouteFinder's reward normalisation (docs/PROTOCOLS.md §7.2, `normalize_reward:
// exponential, norm_operation: div, alpha: 0.25`): instances are grouped by variant; each group's
// rewards are divided by the absolute value of a running mean of that group's rewards,
// m <- m_new on the group's first batch, then m <- (1 - alpha) m + alpha m_new.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <ATen/core/Tensor.h>

#include "envs/instance.h"

namespace nco::train {

enum class RewardGrouping {
  /// RouteFinder's code: keyed by (backhaul_class == 1, O, TW, L), but every generated instance
  /// has class 1, so B and non-B instances share a group: effectively (O, TW, L).
  RouteFinder,
  /// One group per variant (O, B, MB, L, TW): what the method describes.
  Variant,
};

RewardGrouping parse_reward_grouping(const std::string& name);

class RewardNormalizer {
 public:
  explicit RewardNormalizer(double alpha = 0.25, RewardGrouping grouping = RewardGrouping::RouteFinder);

  /// reward (B, P) of `instance`'s rows -> the normalised reward (B, P); updates the running means.
  at::Tensor normalize(const at::Tensor& reward, const Instance& instance);

  /// The running means by group key, for checkpoints (exact resume).
  const std::map<int, double>& means() const { return means_; }
  void set_means(std::map<int, double> means) { means_ = std::move(means); }

  /// The group key of each instance (flag bits).
  std::vector<int> groups(const Instance& instance) const;

 private:
  double alpha_;
  RewardGrouping grouping_;
  std::map<int, double> means_;
};

}  // namespace nco::train
