// Progress of a long job: a live line with ETA on a terminal, periodic log lines otherwise.
#pragma once

#include <chrono>
#include <string>

namespace nco::train {

class Progress {
 public:
  /// `total` units of work (steps), `done` of them already (a resume).
  Progress(int64_t total, int64_t done);
  ~Progress();

  /// Reports `done` units and a status text; on a terminal redraws the line, otherwise logs it.
  void update(int64_t done, const std::string& status);
  /// Ends the live line (before other output).
  void finish();

  static bool interactive();

 private:
  int64_t total_, start_done_;
  std::chrono::steady_clock::time_point start_;
  bool live_ = false;
};

/// "1h02m" / "3m05s" / "12s".
std::string format_duration(double seconds);

}  // namespace nco::train
