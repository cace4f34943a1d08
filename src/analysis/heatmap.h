// The paper-style similarity heatmap: one panel per model, side by side, on one colour scale
// (darker = more similar), visited entries white, both axes the customers in that model's tour
// order; a colour bar with the scale's ends and a caption saying how to read it.
#pragma once

#include <string>
#include <vector>

#include "io/png.h"
#include "analysis/similarity.h"

namespace nco::train {

struct HeatmapPanel {
  std::string title;
  const SimilarityMatrix* matrix = nullptr;
};

/// The figure. The scale runs from the smallest to the largest shown value over all panels.
/// Throws Error if there is no panel or a panel has no matrix.
RgbImage similarity_heatmap(const std::vector<HeatmapPanel>& panels, const std::string& caption);

}  // namespace nco::train
