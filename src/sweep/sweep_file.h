// A sweep file: base run configuration(s), keys set for every point, axes (the cross product of
// config keys, with `zip` groups of keys that move together), the point-name template, the
// stages each point runs (train, then eval; or eval only of given checkpoints), the report's
// layout and the resources a cluster scheduler gives each point.
//
//   name: cpu_mtpomo_pre_fge_carm
//   base: ../../cpu/mtpomo_carm.yaml          # relative to the sweep file; `extends` works inside
//   set: {env.size: 50, train.epochs: 10}     # every point (nested or dotted keys)
//   axes:
//     - model.strategy: [pre, fge, carm]
//     - seed: [1, 2, 3]
//     - zip: {model.backbone: [mtpomo, mvmoe], point.checkpoint: [a.pt, b.pt]}
//   point_name: "{model.strategy}-seed{seed}"
//   stages: {train: true, eval: {suite: mvmoe50, num: 200}, analyze: {suite: mvmoe50, num: 100}}
//   report: {row: "{model.strategy}", replicate: seed, baseline: pre}
//
// Loading validates everything before any point runs: unknown keys get the nearest valid key,
// every point's configuration is resolved and checked, and errors name the file, line and key.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"

namespace nco::sweep {

/// The `point.*` keys: what a point evaluates when it does not train (an axis or `set` may
/// give them like any config key).
const ConfigSchema& point_schema();

/// The eval stage: the datasets of a suite (`eval.suite`, a config key) and/or explicit files.
struct EvalStage {
  bool enabled = false;
  std::vector<std::string> data, reference;  ///< --data / --reference pairs ("none": no reference)
  std::string variant;                        ///< variant of .pkl files whose name does not tell it
  /// Evaluate only the datasets of variants the point trained on (single-task sweeps, where
  /// each point is one variant's model).
  bool seen_only = false;
};

/// The analysis stage (nco-analyze on the point's model, after its eval stage): the similarity
/// summary over `num` instances of each dataset (with the heatmap of instance `index`) and the
/// share of hidden customers along the model's and the reference tours.
struct AnalyzeStage {
  bool enabled = false;
  std::string suite;                          ///< a named suite under the point's data.root
  std::vector<std::string> data, reference;   ///< explicit files ("none": no reference)
  std::string variant;
  int64_t num = 100, index = 0;
  double gamma = 2e-3;
  bool masks = true, heatmaps = true;

  /// One "key: value" line per setting: a point whose analysis ran with other settings is
  /// analysed again (its training and evaluation are kept).
  std::string fingerprint_text() const;
};

struct ReportSpec {
  std::string row_template;          ///< row label of a point ("{model.strategy}")
  std::string replicate_key;         ///< axis whose values are replicates (mean ± std over it); "" = none
  std::optional<std::string> baseline;  ///< row label every other row is compared with
  std::vector<std::string> seen;     ///< variants counted as seen; empty: every variant a point trained on
  /// nco-eval column the tables show (report_metrics()); "" = gap_pct, or obj where no dataset has a reference
  std::string metric;
  int64_t bootstrap_resamples = 2000;
  int64_t bootstrap_seed = 0;
};

/// The nco-eval summary columns a report's tables can show: the gap, the gap after `--improve`'s
/// local search, the mean cost.
const std::vector<std::string>& report_metrics();

/// What `--emit slurm` asks of the scheduler for each point.
struct Resources {
  int64_t cpus_per_task = 2;
  std::string mem = "8G";
  std::string time = "24:00:00";
  std::string partition;
  int64_t max_parallel = 0;  ///< array tasks at once (0: no limit)
  std::vector<std::string> extra;  ///< further #SBATCH lines, verbatim
};

/// One axis: a single key, or a zip group whose keys take their i-th values together.
struct Axis {
  std::vector<std::string> keys;
  std::vector<std::vector<std::string>> values;  ///< values[k][i]: YAML text of key k's i-th value
  std::string origin;                            ///< file:line
  std::size_t size() const { return values.empty() ? 0 : values.front().size(); }
};

/// One axis key's value at a point.
struct Assignment {
  std::string key;
  std::string yaml;     ///< as applied to the configuration
  std::string display;  ///< as it appears in names, labels and results.csv ("pre", "CVRP+VRPTW")
};

struct SweepPoint {
  int64_t index = 0;
  std::string name, row, replicate;
  std::vector<Assignment> assignments;  ///< in axis order
  std::string dir;                                               ///< the point's run directory
  Config config;  ///< the run configuration (run.dir = dir)
  Config point;   ///< the point.* keys

  /// The text that identifies the work of this point, one "key: value" line per setting: the
  /// sweep's stages, then the point keys and the run configuration that differ from their
  /// defaults, without the execution-only keys (thread counts, data.root). A finished point whose text
  /// changed is not silently reused.
  std::string fingerprint_text(const EvalStage& eval, bool train) const;
};

struct Sweep {
  std::string file;                     ///< the sweep file
  std::string name, dir;                ///< sweep name; directory of the points and the report
  std::vector<std::string> base;        ///< base config files (resolved paths)
  std::vector<std::string> overrides;   ///< command-line key=value, for every point
  std::vector<Axis> axes;
  std::string name_template;
  bool train = true;
  EvalStage eval;
  AnalyzeStage analyze;
  ReportSpec report;
  Resources resources;
  std::vector<SweepPoint> points;

  /// The labels of the report's rows, in order of first appearance.
  std::vector<std::string> rows() const;
  /// The point with index `name_or_index` if it is a number (as a job array passes it), else the
  /// point of that name; throws ConfigError listing the choices.
  const SweepPoint& find_point(const std::string& name_or_index) const;
};

/// Loads and expands a sweep file; `overrides` ("key=value") apply to every point, after the
/// file's own settings. Throws ConfigError naming the file, line and key of the first problem.
Sweep load_sweep(const std::string& file, const std::vector<std::string>& overrides = {});

/// Replaces every "{key}" of `pattern` with `lookup(key)`; throws ConfigError (naming `origin`)
/// on an unbalanced brace or a key `lookup` does not know (it returns nullopt).
std::string render_template(const std::string& pattern, const std::string& origin,
                            const std::function<std::optional<std::string>(const std::string&)>& lookup);

}  // namespace nco::sweep
