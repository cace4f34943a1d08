// `nco-sweep --emit slurm DIR`: on a cluster the points go to its scheduler, not to a runner of
// ours. Writes a job-array script (one array task per point, each running
// `nco-sweep --config SWEEP --point $SLURM_ARRAY_TASK_ID`, resources from the sweep file), a
// report job, and submit.sh, which submits the array and then the report once every task ended.
#pragma once

#include <string>
#include <vector>

#include "sweep/sweep_file.h"

namespace nco::sweep {

struct SlurmScripts {
  std::string array, report, submit;  ///< the paths written
};

/// `executable` and `sweep_args` (the sweep file and overrides, made absolute by the caller)
/// are what each task runs, from `workdir`.
SlurmScripts write_slurm_scripts(const Sweep& sweep, const std::string& out_dir, const std::string& executable,
                                 const std::vector<std::string>& sweep_args, const std::string& workdir);

/// A word for a POSIX shell: single-quoted unless it needs no quotes.
std::string shell_quote(const std::string& word);

}  // namespace nco::sweep
