// Optimality gaps exactly as the official testers compute them (docs/PROTOCOLS.md §8): per
// instance gap = (cost - ref) / ref x 100, and the reported gap is the MEAN OF THE PER-INSTANCE
// GAPS, not the gap of the mean costs. References that are missing or unusable (not a finite
// positive cost) are counted and left out of the gap and reference means, never averaged in.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

namespace nco::train {

struct InstanceScore {
  int64_t index = 0;            ///< position in the file
  double obj = 0.0;             ///< best cost over starts and augmentations (file units)
  double obj_noaug = 0.0;       ///< best over starts of the identity transform
  std::optional<double> ref;    ///< usable reference cost
  std::optional<double> obj_improved;  ///< after the classical solver's local search (eval.improve)
  /// With a test-time search (eval.search), `obj` is the searched tour's cost and this the plain
  /// greedy decoding's (best over starts and augmentations), for the same instance.
  std::optional<double> obj_greedy;
  /// Whether the reference's tour was replayed through the env's rules, and whether they refused
  /// it (a reference the model could never match under those rules: an exact capacity fit that
  /// float32 overshoots, a time window missed by 1e-4, a relaxed backhaul rule).
  bool ref_checked = false, ref_refused = false;
};

/// A reference cost if it can serve as a gap denominator.
std::optional<double> usable_reference(double cost);

double gap_pct(double obj, double ref);

struct GapSummary {
  int64_t instances = 0;
  int64_t with_reference = 0;
  int64_t reference_missing = 0;  ///< instances whose reference was absent or unusable
  double obj = 0.0, obj_noaug = 0.0;  ///< means over every instance
  std::optional<double> ref_obj, gap_pct, gap_noaug_pct;  ///< means over instances with a reference
  std::optional<double> obj_improved;     ///< mean over every instance, when every instance was improved
  std::optional<double> gap_improved_pct; ///< mean over instances with a reference, likewise
  std::optional<double> obj_greedy, gap_greedy_pct;  ///< likewise, when every instance was searched
  /// Where every instance's reference tour was replayed (ref_checked): how many the env refused,
  /// and the mean gap over the instances whose reference it accepts.
  bool references_checked = false;
  int64_t reference_refused = 0;
  std::optional<double> gap_accepted_pct;
};

GapSummary summarize(const std::vector<InstanceScore>& scores);

}  // namespace nco::train
