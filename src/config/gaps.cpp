#include "config/gaps.h"

#include <cmath>

namespace nco::train {

std::optional<double> usable_reference(double cost) {
  if (!std::isfinite(cost) || cost <= 0.0) return std::nullopt;
  return cost;
}

double gap_pct(double obj, double ref) { return (obj - ref) / ref * 100.0; }

GapSummary summarize(const std::vector<InstanceScore>& scores) {
  GapSummary s;
  double ref_sum = 0.0, gap_sum = 0.0, gap_noaug_sum = 0.0, improved_sum = 0.0, gap_improved_sum = 0.0;
  double gap_accepted_sum = 0.0, greedy_sum = 0.0, gap_greedy_sum = 0.0;
  int64_t accepted = 0;
  bool all_improved = !scores.empty(), all_searched = !scores.empty();
  s.references_checked = !scores.empty();
  for (const auto& x : scores) {
    s.references_checked &= x.ref_checked;
    s.reference_refused += x.ref_refused;
    all_improved &= x.obj_improved.has_value();
    if (x.obj_improved) {
      improved_sum += *x.obj_improved;
      if (x.ref) gap_improved_sum += gap_pct(*x.obj_improved, *x.ref);
    }
    all_searched &= x.obj_greedy.has_value();
    if (x.obj_greedy) {
      greedy_sum += *x.obj_greedy;
      if (x.ref) gap_greedy_sum += gap_pct(*x.obj_greedy, *x.ref);
    }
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
    if (x.ref_checked && !x.ref_refused) {
      ++accepted;
      gap_accepted_sum += gap_pct(x.obj, *x.ref);
    }
  }
  if (!s.references_checked) s.reference_refused = 0;
  if (s.references_checked && accepted > 0) s.gap_accepted_pct = gap_accepted_sum / static_cast<double>(accepted);
  if (s.instances > 0) {
    s.obj /= static_cast<double>(s.instances);
    s.obj_noaug /= static_cast<double>(s.instances);
  }
  if (s.with_reference > 0) {
    const auto n = static_cast<double>(s.with_reference);
    s.ref_obj = ref_sum / n;
    s.gap_pct = gap_sum / n;
    s.gap_noaug_pct = gap_noaug_sum / n;
    if (all_improved) s.gap_improved_pct = gap_improved_sum / n;
    if (all_searched) s.gap_greedy_pct = gap_greedy_sum / n;
  }
  if (all_improved) s.obj_improved = improved_sum / static_cast<double>(s.instances);
  if (all_searched) s.obj_greedy = greedy_sum / static_cast<double>(s.instances);
  return s;
}

}  // namespace nco::train
