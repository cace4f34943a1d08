// Where one sweep point stands, read from its run directory, so a re-run of a sweep skips what is
// finished, resumes what is half done and re-runs what failed, and never reuses results of a
// point whose configuration has since changed.
//
// A point directory holds, beside the trainer's run files: point.resolved.yaml (the point's
// fingerprint text, written when it starts), point.yaml (its record, written when it ends, done
// or failed), gaps.csv and instances.csv.gz (the eval stage's outputs; instances.csv while the
// stage runs) and point.log.
//
// A finished point is recognised from its record, fingerprint and gaps alone, so a results
// directory committed without the bulky files (checkpoints, models over a size limit) still
// reports, and a rerun of the sweep on it trains and evaluates nothing again.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace nco::sweep {

struct PointRecord {
  std::string status;       ///< "done" or "failed"
  std::string fingerprint;  ///< SHA-256 of the fingerprint text it ran with
  int64_t parameters = 0;
  /// train_seconds: the training's over every sitting (metrics.csv's last elapsed_s: the
  /// trainer's clock, carried across resumes, at its last logged step); eval_seconds: the
  /// evaluation stage's.
  double train_seconds = 0.0, eval_seconds = 0.0;
  std::string weights_sha256;
  std::string error;        ///< failed: what went wrong
};

/// The point.yaml of `dir`, if there is one. Throws DataError naming the file and field of a
/// malformed record.
std::optional<PointRecord> read_point_record(const std::string& dir);
void write_point_record(const std::string& dir, const PointRecord& record);

enum class PointStatus {
  New,      ///< nothing done yet
  Partial,  ///< started: resumes from what it left (a training checkpoint, a trained model)
  Done,     ///< finished with the current configuration
  Failed,   ///< its last run failed; runs again
  Changed,  ///< ran (or started) with another configuration: refused unless forced
};

std::string status_name(PointStatus status);

struct PointState {
  PointStatus status = PointStatus::New;
  std::vector<std::string> changes;  ///< Changed: "key: old -> new"
  std::string error;                 ///< Failed: the recorded error
  std::optional<PointRecord> record; ///< the point's point.yaml, if it has one
};

/// Inspects the point directory `dir` against the fingerprint text the point would run with now.
PointState inspect_point(const std::string& dir, const std::string& fingerprint_text, bool needs_model, bool needs_gaps);

/// Whether the analysis stage of the point in `dir` ran to its end with these settings (the
/// marker it writes last holds them).
bool analysis_current(const std::string& dir, const std::string& analysis_fingerprint_text);

/// The keys whose lines differ between two fingerprint texts ("key: a -> b"; a key absent from
/// one of them is at its default there: "key: (default) -> b").
std::vector<std::string> fingerprint_changes(const std::string& before, const std::string& after);

std::string sha256_hex(const std::string& text);

namespace point_files {
inline std::string fingerprint(const std::string& dir) { return dir + "/point.resolved.yaml"; }
inline std::string record(const std::string& dir) { return dir + "/point.yaml"; }
inline std::string gaps(const std::string& dir) { return dir + "/gaps.csv"; }
/// The per-instance rows while the eval stage writes them, and compressed once it is done.
inline std::string instances(const std::string& dir) { return dir + "/instances.csv"; }
inline std::string instances_gz(const std::string& dir) { return dir + "/instances.csv.gz"; }
inline std::string log(const std::string& dir) { return dir + "/point.log"; }
inline std::string model(const std::string& dir) { return dir + "/model.pt"; }
inline std::string checkpoint(const std::string& dir) { return dir + "/checkpoints/last.pt"; }
/// The analysis stage's outputs, and the settings they were made with (written last).
inline std::string analysis(const std::string& dir) { return dir + "/analysis"; }
inline std::string analysis_marker(const std::string& dir) { return dir + "/analysis/analysis.resolved.yaml"; }
}  // namespace point_files

}  // namespace nco::sweep
