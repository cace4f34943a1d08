#include "runtime/progress.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdio>

namespace nco::train {

std::string format_duration(double seconds) {
  const auto s = static_cast<long>(seconds + 0.5);
  char buf[32];
  if (s >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else if (s >= 60) std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  else std::snprintf(buf, sizeof buf, "%lds", s);
  return buf;
}

bool Progress::interactive() { return ::isatty(STDERR_FILENO) == 1; }

Progress::Progress(int64_t total, int64_t done) : total_(total), start_done_(done), start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { finish(); }

void Progress::update(int64_t done, const std::string& status) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done - start_done_) / elapsed : 0;
  const std::string eta = rate > 0 ? format_duration(static_cast<double>(total_ - done) / rate) : "?";
  const double percent = total_ ? 100.0 * static_cast<double>(done) / static_cast<double>(total_) : 100.0;
  if (interactive()) {
    std::fprintf(stderr, "\r\033[K%5.1f%% %s  ETA %s", percent, status.c_str(), eta.c_str());
    std::fflush(stderr);
    live_ = true;
  } else {
    spdlog::info("{:.1f}% {} ETA {}", percent, status, eta);
  }
}

void Progress::finish() {
  if (live_) {
    std::fprintf(stderr, "\n");
    live_ = false;
  }
}

}  // namespace nco::train
