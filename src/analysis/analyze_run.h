// nco-analyze's two jobs as library calls (the app and nco-sweep's analysis stage run these):
//   * similarity: per model and dataset, the heatmap of one instance (CSV matrices, PNG) and the
//     scalar summary over the dataset's instances;
//   * masks: how much of the unvisited customers the feasibility mask hides, along reference
//     or model tours.
// Every output is written atomically; the summary tables are rewritten after each dataset.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/csv.h"
#include "problem/variant.h"
#include "models/checkpoint.h"
#include "config/eval_config.h"
#include "config/suites.h"

namespace nco::train {

/// A model under study and the name its rows, files and panels carry.
struct StudiedModel {
  std::string label;       ///< file-name safe: letters, digits, '-', '_', '.'
  std::string checkpoint;  ///< where it came from
  model::LoadedModel model;
};

/// `name` with every character but letters, digits, '-', '_' and '.' replaced by '_' (a file or
/// folder name: dataset rows, model labels, sweep points).
std::string file_safe_name(const std::string& name);

/// Labels "<backbone>-<strategy>" for each model ("#2", "#3" appended to repeats), or the given
/// ones. Throws ConfigError if `given` is not empty and does not have one label per model, or a
/// label is not file-name safe.
std::vector<std::string> model_labels(const std::vector<model::ModelConfig>& models, const std::vector<std::string>& given);

struct SimilarityJob {
  std::vector<StudiedModel> models;
  std::vector<DatasetSpec> datasets;
  EvalConfig eval;          ///< data root, offset, seed, POMO size; eval.num is ignored (see below)
  double gamma = 2e-3;
  int64_t index = 0;        ///< heatmap instance (within [offset, ...))
  int64_t start = -1;       ///< its POMO start; -1: the best tour's
  bool heatmaps = true;
  int64_t summary_num = 0;  ///< instances of the summary per dataset (0: none)
  int64_t batch = 32;       ///< instances decoded together for the summary
  std::string out_dir;
};

/// One row of the summary: the mean and sample spread over instances of similarity_statistics.
struct SimilaritySummaryRow {
  std::string dataset, variant, model, checkpoint;
  int64_t instances = 0;
  double cost = 0.0;
  /// mean, std over instances of: unvisited, chosen, chosen_rank, chosen_rank_fraction,
  /// feasible, hidden (instances where a quantity is undefined are left out of it).
  std::vector<double> mean, std;
};

/// The summary's quantities, in SimilaritySummaryRow order.
const std::vector<std::string>& similarity_quantities();

/// Runs the job; writes under out_dir: <dataset>/heatmap.png, <dataset>/similarity_<model>.csv,
/// <dataset>/tours.csv, and (with summary_num) similarity_summary.csv / .md. Returns the rows.
std::vector<SimilaritySummaryRow> run_similarity(const SimilarityJob& job);

CsvTable similarity_summary_csv(const std::vector<SimilaritySummaryRow>& rows);
std::string similarity_summary_markdown(const std::vector<SimilaritySummaryRow>& rows);

struct MaskJob {
  std::vector<DatasetSpec> datasets;  ///< with references where those tours are studied
  std::vector<StudiedModel> models;   ///< their greedy tours too (may be empty)
  bool reference_tours = true;        ///< study the datasets' reference solutions
  Protocol protocol = Protocol::Mvmoe;  ///< of the files, when no model says it
  EvalConfig eval;
  std::string out_dir;                ///< masks.csv, masks.md ("" = not written)
};

struct MaskSummaryRow {
  std::string dataset, variant, tours;  ///< tours: "reference" or a model label
  int64_t instances = 0, states = 0;
  double hidden_fraction = 0, hidden_fraction_std = 0, unvisited = 0, hidden = 0;
  std::vector<std::pair<std::string, double>> rules;  ///< mean fraction hidden by each rule
};

std::vector<MaskSummaryRow> run_masks(const MaskJob& job);

CsvTable mask_summary_csv(const std::vector<MaskSummaryRow>& rows);
std::string mask_summary_markdown(const std::vector<MaskSummaryRow>& rows);

}  // namespace nco::train
