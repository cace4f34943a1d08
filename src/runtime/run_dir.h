// A run directory: config.resolved.yaml, log.txt, metrics.csv, validation.csv,
// checkpoints/{last,epoch-N}.pt, model.pt and weights.sha256 at the end.
#pragma once

#include <string>

namespace nco::train {

class RunDirectory {
 public:
  /// For a new run: creates `path` (and parents); throws Error if it already holds a run or is
  /// not writable. For a resume: requires the run's files.
  static RunDirectory create(const std::string& path);
  static RunDirectory existing(const std::string& path);
  /// The paths of a run directory at `path`, whatever it holds (no checks).
  static RunDirectory at(const std::string& path) { return RunDirectory(path); }

  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  std::string config() const { return file("config.resolved.yaml"); }
  std::string last_checkpoint() const { return file("checkpoints/last.pt"); }
  /// The checkpoint before the last, kept so that a damaged last.pt can fall back to it.
  std::string previous_checkpoint() const { return file("checkpoints/last.prev.pt"); }
  /// Whether the run saved a checkpoint it can resume from.
  bool has_checkpoint() const;
  std::string epoch_checkpoint(int64_t epoch) const;

 private:
  explicit RunDirectory(std::string path) : path_(std::move(path)) {}
  std::string path_;
};

}  // namespace nco::train
