// The sweep's analysis tables, gathered from the points' analysis stage (analysis/ in each
// point directory), beside the gap table:
//   similarity.md / .csv  per configuration row and dataset: the similarity summary's means,
//                         mean ± std over the row's replicates
//   masks.md / .csv       per dataset: the share of unvisited customers hidden per step along
//                         the reference tours and along each row's model tours
#pragma once

#include <string>
#include <vector>

#include "sweep/sweep_file.h"

namespace nco::sweep {

/// Whether `point` (finished or not) still has its analysis stage to run: the sweep has one and
/// the point's analysis/ does not hold its outputs for the current settings.
bool analysis_pending(const Sweep& sweep, const SweepPoint& point);

/// Writes the tables into sweep.dir if some finished point has analysis outputs; returns the
/// files written (none otherwise).
std::vector<std::string> write_analysis_report(const Sweep& sweep);

}  // namespace nco::sweep
