// Runs one sweep point in this process: its train stage (fresh, or resumed exactly from the
// point's last checkpoint), then its eval stage, then its record. What `nco-sweep --point K`
// does, whether the sweep's own process pool or a cluster's job array started it.
#pragma once

#include "sweep/sweep_file.h"

namespace nco::sweep {

struct PointRunOptions {
  int threads = 0;     ///< cores (workers) of the point (0: the configuration's)
  bool force = false;  ///< discard the results of a point whose configuration changed
};

/// Runs `point` to its end and returns the process exit code: 0 when it is done (now or
/// before), 128 + signal when a stop signal interrupted it (its progress is saved; running it
/// again resumes). Errors are recorded in the point's point.yaml, then rethrown.
int run_point(const Sweep& sweep, const SweepPoint& point, const PointRunOptions& options);

}  // namespace nco::sweep
