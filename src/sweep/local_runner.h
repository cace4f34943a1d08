// Runs sweep points on this machine as separate processes (`nco-sweep --point K`), N at a time,
// with the cores split between them, each writing to its own point.log; one progress line for
// the sweep. A point that fails does not stop the others. A stop signal is passed on to the
// running points (they save their progress) and no new point starts.
#pragma once

#include <string>
#include <vector>

#include "sweep/sweep_file.h"

namespace nco::sweep {

struct LocalRunOptions {
  std::string executable;                ///< the nco-sweep binary that runs a point
  std::vector<std::string> point_args;   ///< arguments before "--point K" (the sweep file, overrides, --force)
  int jobs = 1;
  int threads_per_job = 1;
};

struct LocalRunOutcome {
  int64_t done = 0, failed = 0;
  int stop_signal = 0;  ///< non-zero: interrupted by this signal
};

LocalRunOutcome run_points_locally(const std::vector<const SweepPoint*>& points, const LocalRunOptions& options);

}  // namespace nco::sweep
