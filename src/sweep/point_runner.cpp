#include "sweep/point_runner.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <ATen/Parallel.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <thread>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include "core/atomic_file.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/strings.h"
#include "problem/env_config.h"
#include "io/gzip.h"
#include "models/checkpoint.h"
#include "models/model.h"
#include "analysis/analyze_run.h"
#include "eval/eval_run.h"
#include "runtime/launcher.h"
#include "runtime/run_dir.h"
#include "runtime/signals.h"
#include "sweep/analysis_report.h"
#include "sweep/point_state.h"
#include "runtime/thread_layout.h"
#include "train/trainer.h"

namespace nco::sweep {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// A point's training seconds over every sitting: the trainer's clock, which its checkpoints carry
// across a resume, at the last step metrics.csv logged (so the validation after the last epoch is
// not in it; this process's own seconds would leave out the sittings before an interruption).
// `this_sitting` where the run logged no row.
double training_seconds(const std::string& dir, double this_sitting) {
  const std::string path = dir + "/metrics.csv";
  if (!file_exists(path)) return this_sitting;
  const CsvTable metrics = read_csv(path);
  if (metrics.rows() == 0 || !metrics.has_column("elapsed_s")) return this_sitting;
  const std::string& last = metrics.row(metrics.rows() - 1)[metrics.column("elapsed_s")];
  const auto seconds = parse_double(last);
  if (!seconds) throw DataError(path + ": last row's elapsed_s '" + last + "' is not a number");
  return *seconds;
}

// One process at a time works on a point: a sweep re-run while an orphaned point process is
// still saving its checkpoint waits for it instead of writing the same files.
class PointLock {
 public:
  explicit PointLock(const std::string& dir) {
    const std::string path = dir + "/.lock";
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw Error(path + ": cannot open the point's lock file");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      spdlog::info("{}: another process is running this point; waiting for it", dir);
      if (::flock(fd_, LOCK_EX) != 0) throw Error(path + ": cannot lock the point");
    }
  }
  ~PointLock() { ::close(fd_); }
  PointLock(const PointLock&) = delete;
  PointLock& operator=(const PointLock&) = delete;

 private:
  int fd_ = -1;
};

// --force on a changed point: its old results go, its log and lock stay.
void discard_results(const std::string& dir) {
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name == ".lock" || name == "point.log") continue;
    fs::remove_all(entry.path());
  }
}

Config with_threads(Config config, int threads) {
  if (threads > 0) {
    config.set("train.threads", std::to_string(threads), "nco-sweep --threads");
    config.set("eval.threads", std::to_string(threads), "nco-sweep --threads");
  }
  return config;
}

// A point with train.nproc > 1 trains as `nco-train --nproc N` would: its workers are nco-train
// processes (the executable next to this one) on loopback, started fresh or resumed.
std::optional<std::string> train_with_workers(const SweepPoint& point, int threads, int64_t nproc, int& stop_signal_out) {
  const std::string& dir = point.dir;
  std::vector<std::string> args{"nco-train"};
  if (train::RunDirectory::at(dir).has_checkpoint()) {
    args.insert(args.end(), {"--resume", dir});
  } else {
    for (const char* stale : {"config.resolved.yaml", "metrics.csv", "validation.csv", "log.txt"}) fs::remove(dir + "/" + stale);
    const std::string request = dir + "/train.request.yaml";
    write_file_atomic(request, with_threads(point.config, threads).dump());
    args.insert(args.end(), {"--config", request, "run.dir=" + dir});
  }
  spdlog::info("{}: training with {} worker processes", point.name, nproc);
  const int code = train::launch_local_workers(static_cast<int>(nproc), args, 30, train::sibling_executable("nco-train"));
  if (code > 128 && file_exists(train::RunDirectory::at(dir).last_checkpoint())) {
    stop_signal_out = code - 128;
    return std::nullopt;
  }
  if (code != 0) throw Error(point.name + ": training with " + std::to_string(nproc) + " processes failed (exit code " + std::to_string(code) + "); see " + dir + "/log.txt");
  return std::string(trim(read_file(dir + "/weights.sha256")));
}

// Trains the point, resuming from its checkpoint if it has one. Returns the weights digest, or
// nullopt when a stop signal interrupted it (progress saved).
std::optional<std::string> train_stage(const SweepPoint& point, int threads, int& stop_signal_out) {
  const std::string& dir = point.dir;
  if (file_exists(point_files::model(dir)) && file_exists(dir + "/weights.sha256")) {
    spdlog::info("{}: trained already ({})", point.name, point_files::model(dir));
    return std::string(trim(read_file(dir + "/weights.sha256")));
  }
  const int64_t nproc = point.config.get_int_at_least("train.nproc", 1);
  if (nproc > 1) return train_with_workers(point, threads, nproc, stop_signal_out);
  train::TrainResult result;
  if (train::RunDirectory::at(dir).has_checkpoint()) {
    // The fingerprint matched, so the stored configuration is this point's up to its thread
    // counts; resuming with the stored one keeps the run bitwise what it would have been.
    const auto run_dir = train::RunDirectory::existing(dir);
    const Config stored = Config::from_yaml(point.config.schema(), read_file(run_dir.config()), run_dir.config());
    result = train::train(stored, run_dir, true);
  } else {
    // A run killed before its first checkpoint left only its config: start it again.
    for (const char* stale : {"config.resolved.yaml", "metrics.csv", "validation.csv", "log.txt"}) fs::remove(dir + "/" + stale);
    const Config config = with_threads(point.config, threads);
    result = train::train(config, train::RunDirectory::create(dir), false);
  }
  if (!result.finished) {
    stop_signal_out = result.stop_signal;
    return std::nullopt;
  }
  return result.digest;
}

// stages.eval.seen_only: the datasets of the variants the point trained on.
std::vector<train::DatasetSpec> trained_on(const std::vector<train::DatasetSpec>& datasets, const Config& config) {
  const EnvConfig env = read_env_config(config);
  std::vector<train::DatasetSpec> out;
  for (const auto& d : datasets) {
    if (d.variant && std::find(env.variants.begin(), env.variants.end(), *d.variant) != env.variants.end()) out.push_back(d);
  }
  if (out.empty()) {
    throw ConfigError("stages.eval.seen_only: none of the " + std::to_string(datasets.size()) + " datasets is of a variant the point "
                      "trained on (env.variants " + config.text("env.variants") + ")");
  }
  return out;
}

model::LoadedModel point_model(const Sweep& sweep, const SweepPoint& point) {
  if (sweep.train) {
    const std::string path = point_files::model(point.dir);
    if (!file_exists(path)) {
      throw Error(point.name + ": " + path + " is missing (a committed results directory leaves out models over its size "
                  "limit; the record keeps the weights digest): run the point again with --force to retrain it");
    }
    return model::load_model(path);
  }
  const std::string checkpoint = point.point.get_string("point.checkpoint");
  if (point.point.get_string("point.from") == "official") {
    return model::load_official(checkpoint, point.point.get_string("point.backbone"), point.point.get_int("point.heads"));
  }
  return model::load_model(checkpoint);
}

// nco-analyze on the point's model: the similarity summary (and heatmap) and the hidden-customer
// shares, in the point's analysis/ folder; the marker with the settings is written last, so an
// interrupted analysis runs again.
void analysis_stage(const Sweep& sweep, const SweepPoint& point, const model::LoadedModel& m, int threads) {
  const AnalyzeStage& a = sweep.analyze;
  train::EvalConfig eval = train::read_eval_config(with_threads(point.config, threads));
  eval.suite = a.suite.empty() ? std::nullopt : std::optional<std::string>(a.suite);
  const auto datasets = train::evaluation_datasets(eval, a.data, a.reference, a.variant);
  const std::string dir = point_files::analysis(point.dir);
  fs::create_directories(dir);
  fs::remove(point_files::analysis_marker(point.dir));
  const std::string label = train::file_safe_name(point.name);
  const std::string checkpoint = sweep.train ? point_files::model(point.dir) : point.point.get_string("point.checkpoint");
  const std::vector<train::StudiedModel> models{{label, checkpoint, m}};
  train::use_single_threaded_kernels();
  train::SimilarityJob job;
  job.models = models;
  job.datasets = datasets;
  job.eval = eval;
  job.gamma = a.gamma;
  job.index = a.index;
  job.heatmaps = a.heatmaps;
  job.summary_num = a.num;
  job.out_dir = dir;
  train::run_similarity(job);
  if (a.masks) {
    train::MaskJob masks;
    masks.datasets = datasets;
    masks.models = models;
    masks.protocol = m.config.protocol;
    masks.eval = eval;
    masks.eval.num = a.num;
    masks.out_dir = dir;
    train::run_masks(masks);
  }
  write_file_atomic(point_files::analysis_marker(point.dir), a.fingerprint_text());
}

}  // namespace

int run_point(const Sweep& sweep, const SweepPoint& point, const PointRunOptions& options) {
  fs::create_directories(point.dir);
  PointLock lock(point.dir);
  const std::string fingerprint = point.fingerprint_text(sweep.eval, sweep.train);
  const PointState state = inspect_point(point.dir, fingerprint, sweep.train, sweep.eval.enabled);
  if (state.status == PointStatus::Done) {
    if (!analysis_pending(sweep, point)) {
      spdlog::info("{}: done already", point.name);
      return 0;
    }
    // A finished point whose analysis is missing or was made with other settings: analyse only.
    spdlog::info("{}: done already; running its analysis stage", point.name);
    analysis_stage(sweep, point, point_model(sweep, point), options.threads);
    return 0;
  }
  if (state.status == PointStatus::Changed) {
    if (!options.force) {
      throw ConfigError("point '" + point.name + "' (" + point.dir + ") ran with another configuration (" +
                        join(state.changes, "; ") + "): run with --force to discard its results");
    }
    spdlog::warn("{}: configuration changed ({}); --force: discarding its results", point.name, join(state.changes, "; "));
    discard_results(point.dir);
  }
  write_file_atomic(point_files::fingerprint(point.dir), fingerprint);
  fs::remove(point_files::record(point.dir));  // a failed record is replaced by this run's outcome

  PointRecord record;
  record.fingerprint = sha256_hex(fingerprint);
  try {
    if (sweep.train) {
      const auto start = Clock::now();
      int stopped = 0;
      const auto digest = train_stage(point, options.threads, stopped);
      if (!digest) return 128 + stopped;
      record.weights_sha256 = *digest;
      record.train_seconds = training_seconds(point.dir, seconds_since(start));
    }
    const model::LoadedModel m = point_model(sweep, point);
    record.parameters = model::parameter_count(*m.model);
    if (sweep.eval.enabled) {
      if (const int sig = train::stop_signal()) return 128 + sig;
      const auto start = Clock::now();
      const train::EvalConfig eval = train::read_eval_config(with_threads(point.config, options.threads));
      train::use_single_threaded_kernels();
      const std::string label = sweep.train ? point_files::model(point.dir) : point.point.get_string("point.checkpoint");
      auto datasets = train::evaluation_datasets(eval, sweep.eval.data, sweep.eval.reference, sweep.eval.variant);
      if (sweep.eval.seen_only) datasets = trained_on(datasets, point.config);
      train::evaluate_datasets(m, label, datasets, eval, {point_files::gaps(point.dir), point_files::instances(point.dir)});
      // The per-instance rows are what every interval of the report is computed from, and they
      // are committed with the results: compressed (about 4x), written before the plain file goes.
      write_gzip_file_atomic(point_files::instances_gz(point.dir), read_file(point_files::instances(point.dir)));
      fs::remove(point_files::instances(point.dir));
      record.eval_seconds = seconds_since(start);
    }
    if (sweep.analyze.enabled) {
      if (const int sig = train::stop_signal()) return 128 + sig;
      analysis_stage(sweep, point, m, options.threads);
    }
  } catch (const std::exception& e) {
    record.status = "failed";
    record.error = e.what();
    write_point_record(point.dir, record);
    throw;
  }
  record.status = "done";
  write_point_record(point.dir, record);
  spdlog::info("{}: done", point.name);
  return 0;
}

}  // namespace nco::sweep
