#include "train/reward_normalizer.h"

#include <torch/types.h>

#include <cmath>

#include "core/error.h"
#include "core/strings.h"

namespace nco::train {

RewardGrouping parse_reward_grouping(const std::string& name) {
  if (name == "routefinder") return RewardGrouping::RouteFinder;
  if (name == "variant") return RewardGrouping::Variant;
  throw ConfigError("unknown reward grouping '" + name + "': expected routefinder or variant" +
                    did_you_mean(name, {"routefinder", "variant"}));
}

RewardNormalizer::RewardNormalizer(double alpha, RewardGrouping grouping) : alpha_(alpha), grouping_(grouping) {
  if (!(alpha > 0 && alpha <= 1)) throw ConfigError("reward normalisation alpha must lie in (0, 1]");
}

std::vector<int> RewardNormalizer::groups(const Instance& inst) const {
  std::vector<int> out;
  for (const auto& v : inst.variants()) {
    int key = (v.open ? 1 : 0) | (v.tw ? 2 : 0) | (v.limit ? 4 : 0);
    if (grouping_ == RewardGrouping::Variant) key |= (v.backhaul ? 8 : 0) | (v.mixed ? 16 : 0);
    out.push_back(key);
  }
  return out;
}

at::Tensor RewardNormalizer::normalize(const at::Tensor& reward, const Instance& inst) {
  const auto keys = groups(inst);
  const auto key_tensor = torch::tensor(std::vector<int64_t>(keys.begin(), keys.end()), torch::kLong);
  auto scale = torch::ones({reward.size(0), 1}, reward.options());
  std::map<int, bool> seen;
  for (int key : keys) {
    if (seen[key]) continue;
    seen[key] = true;
    const auto rows = (key_tensor == key).nonzero().view({-1});
    const double fresh = reward.detach().index_select(0, rows).mean().item<double>();
    const auto it = means_.find(key);
    const double mean = it == means_.end() ? fresh : (1 - alpha_) * it->second + alpha_ * fresh;
    means_[key] = mean;
    scale.index_fill_(0, rows, 1.0 / std::abs(mean));
  }
  return reward * scale;
}

}  // namespace nco::train
