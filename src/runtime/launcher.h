// Local multi-process launch (`nco-train --nproc N`): N copies of this executable on loopback,
// each with torchrun's variables (RANK, LOCAL_RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT), so a
// worker cannot tell a local launch from one across machines. The launcher forwards SIGINT and
// SIGTERM, and when a worker fails (a non-zero exit, a signal) stops the others and reports which
// rank failed and how.
#pragma once

#include <string>
#include <vector>

namespace nco::train {

/// A free TCP port on the loopback interface.
int free_loopback_port();

/// Runs `argv` as `nproc` workers of `executable` (default: this one; argv[0] is not used) and
/// waits for them.
/// Returns 0 if every worker exits 0, else the first failing worker's exit code (128 + signal
/// for a signal); a failure is printed to stderr naming the rank. `grace_seconds`: how long the
/// other workers get to stop after a failure before they are killed.
int launch_local_workers(int nproc, const std::vector<std::string>& argv, int grace_seconds = 30,
                         const std::string& executable = "/proc/self/exe");

/// A launcher's command line as its workers get it: `argv` without its --nproc option.
std::vector<std::string> worker_arguments(int argc, char** argv);

/// The path of a sibling executable of this one (nco-sweep starting nco-train).
std::string sibling_executable(const std::string& name);

}  // namespace nco::train
