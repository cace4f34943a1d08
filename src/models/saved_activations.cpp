#include "models/saved_activations.h"

#include <algorithm>
#include <atomic>

namespace nco::model {

namespace {

std::atomic<int64_t> limit{0};
std::atomic<int64_t> used{0};

}  // namespace

SavedActivationBudget::SavedActivationBudget(int64_t bytes) : previous_limit_(limit.load()), previous_used_(used.load()) {
  used = 0;
  limit = bytes > 0 ? bytes : 0;
}

SavedActivationBudget::~SavedActivationBudget() {
  limit = previous_limit_;
  used = previous_used_;
}

bool SavedActivationBudget::reserve(int64_t bytes, double share) {
  if (bytes <= 0) return true;
  const auto cap = static_cast<int64_t>(static_cast<double>(limit.load()) * std::clamp(share, 0.0, 1.0));
  // Optimistic take, given back on overflow: concurrent callers never overshoot the cap.
  const int64_t before = used.fetch_add(bytes);
  if (before + bytes <= cap) return true;
  used.fetch_sub(bytes);
  return false;
}

int64_t SavedActivationBudget::reserved() { return used.load(); }

}  // namespace nco::model
