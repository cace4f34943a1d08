#include "sweep/local_runner.h"

#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <map>
#include <thread>

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/error.h"
#include "runtime/progress.h"
#include "runtime/signals.h"
#include "sweep/point_state.h"

namespace nco::sweep {

namespace {

// Starts `argv` with stdout and stderr appended to `log`. The child gets SIGTERM if this process
// dies (even by SIGKILL), so an interrupted sweep leaves no point running unwatched: the point
// saves its progress and the next run resumes it.
pid_t spawn(const std::vector<std::string>& argv, const std::string& log) {
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(log + ": cannot open for writing: " + std::strerror(errno));
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw Error("cannot start a point process: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(128 + SIGTERM);  // the parent died before prctl took effect
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, STDIN_FILENO);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    std::fprintf(stderr, "error: cannot run %s: %s\n", args[0], std::strerror(errno));
    ::_exit(127);
  }
  ::close(fd);
  return pid;
}

// What a point process's exit says, recorded if the process could not record it itself.
void record_abnormal_end(const SweepPoint& point, int status) {
  const auto existing = read_point_record(point.dir);
  if (existing && existing->status == "failed") return;  // the point recorded its own error
  PointRecord r;
  r.status = "failed";
  r.fingerprint = "";
  r.error = WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status)) + " (see " + point_files::log(point.dir) + ")"
                                : "exited with code " + std::to_string(WEXITSTATUS(status)) + " (see " + point_files::log(point.dir) + ")";
  write_point_record(point.dir, r);
}

}  // namespace

LocalRunOutcome run_points_locally(const std::vector<const SweepPoint*>& points, const LocalRunOptions& options) {
  train::install_stop_handlers();
  LocalRunOutcome outcome;
  std::map<pid_t, const SweepPoint*> running;
  std::size_t next = 0;
  int forwarded = 0;
  train::Progress progress(static_cast<int64_t>(points.size()), 0);
  auto status_line = [&] {
    return std::to_string(outcome.done + outcome.failed) + "/" + std::to_string(points.size()) + " points: " +
           std::to_string(outcome.done) + " done, " + std::to_string(running.size()) + " running, " + std::to_string(outcome.failed) +
           " failed";
  };
  progress.update(0, status_line());
  while (next < points.size() || !running.empty()) {
    if (const int sig = train::stop_signal(); sig && !forwarded) {
      forwarded = sig;
      for (const auto& [pid, point] : running) ::kill(pid, SIGTERM);
    }
    while (!forwarded && next < points.size() && static_cast<int>(running.size()) < options.jobs) {
      const SweepPoint* point = points[next++];
      std::filesystem::create_directories(point->dir);
      std::vector<std::string> argv{options.executable};
      argv.insert(argv.end(), options.point_args.begin(), options.point_args.end());
      argv.insert(argv.end(), {"--point", std::to_string(point->index), "--threads", std::to_string(options.threads_per_job)});
      running[spawn(argv, point_files::log(point->dir))] = point;
      progress.update(outcome.done + outcome.failed, status_line());
    }
    if (forwarded && next < points.size()) next = points.size();  // start nothing more
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid <= 0) {
      if (running.empty()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      continue;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const SweepPoint* point = it->second;
    running.erase(it);
    // A point stopped by SIGINT/SIGTERM saved its progress: it is unfinished, not failed.
    const bool interrupted = WIFEXITED(status) && (WEXITSTATUS(status) == 128 + SIGTERM || WEXITSTATUS(status) == 128 + SIGINT);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
      ++outcome.done;
    } else if (!interrupted) {
      ++outcome.failed;
      record_abnormal_end(*point, status);
    }
    progress.update(outcome.done + outcome.failed, status_line());
  }
  progress.finish();
  outcome.stop_signal = forwarded;
  return outcome;
}

}  // namespace nco::sweep
