#include "train/gaps.h"

#include <cmath>

namespace nco::train {

std::optional<double> usable_reference(double cost) {
  if (!std::isfinite(cost) || cost <= 0.0) return std::nullopt;
  return cost;
}

double gap_pct(double obj, double ref) { return (obj - ref) / ref * 100.0; }

GapSummary summarize(const std::vector<InstanceScore>& scores) {
  GapSummary s;
  double ref_sum = 0.0, gap_sum = 0.0, gap_noaug_sum = 0.0;
  for (const auto& x : scores) {
    ++s.instances;
    s.obj += x.obj;
    s.obj_noaug += x.obj_noaug;
    if (!x.ref) {
      ++s.reference_missing;
      continue;
    }
    ++s.with_reference;
    ref_sum += *x.ref;
    gap_sum += gap_pct(x.obj, *x.ref);
    gap_noaug_sum += gap_pct(x.obj_noaug, *x.ref);
  }
  if (s.instances > 0) {
    s.obj /= static_cast<double>(s.instances);
    s.obj_noaug /= static_cast<double>(s.instances);
  }
  if (s.with_reference > 0) {
    const auto n = static_cast<double>(s.with_reference);
    s.ref_obj = ref_sum / n;
    s.gap_pct = gap_sum / n;
    s.gap_noaug_pct = gap_noaug_sum / n;
  }
  return s;
}

}  // namespace nco::train
