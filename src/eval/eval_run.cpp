#include "eval/eval_run.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "problem/dataset.h"
#include "models/fast_decoder.h"
#include "eval/evaluator.h"
#include "runtime/progress.h"

namespace nco::train {

namespace {

// "hgs" for hgs_cvrp50_uniform.pkl next to cvrp50_uniform.pkl, "pyvrp" for 100_sol_pyvrp.npz;
// otherwise the file's stem.
std::string solver_name(const std::string& reference, const std::string& data_stem) {
  const std::string file = reference.substr(reference.rfind('/') + 1);
  const std::string stem = file.substr(0, file.rfind('.'));
  if (ends_with(stem, "_" + data_stem) && stem.size() > data_stem.size() + 1) {
    return stem.substr(0, stem.size() - data_stem.size() - 1);
  }
  if (const auto sol = stem.find("_sol_"); sol != std::string::npos) return stem.substr(sol + 5);
  return stem;
}

}  // namespace

std::vector<DatasetSpec> explicit_datasets(const std::vector<std::string>& data, const std::vector<std::string>& references,
                                           const std::string& variant) {
  if (!references.empty() && references.size() != data.size()) {
    throw ConfigError("give one --reference per --data (" + std::to_string(data.size()) + " --data, " +
                      std::to_string(references.size()) + " --reference; use '--reference none' for a set without one)");
  }
  std::vector<DatasetSpec> out;
  for (std::size_t i = 0; i < data.size(); ++i) {
    DatasetSpec d;
    d.data = data[i];
    const std::string file = data[i].substr(data[i].rfind('/') + 1);
    const std::string stem = file.substr(0, file.rfind('.'));
    d.name = stem;
    if (!variant.empty()) d.variant = Variant::parse(variant);
    else d.variant = variant_from_path(data[i]);
    // RouteFinder's layout names files by size alone (cvrp/test/50.npz): name them as the suites
    // do (CVRP50), so that datasets of several variants stay apart in the tables.
    if (d.variant && !stem.empty() && stem.find_first_not_of("0123456789") == std::string::npos) d.name = d.variant->name() + stem;
    if (!references.empty() && references[i] != "none") {
      d.reference = references[i];
      d.ref_name = solver_name(references[i], stem);
    }
    out.push_back(d);
  }
  return out;
}

std::vector<DatasetSpec> evaluation_datasets(const EvalConfig& eval, const std::vector<std::string>& data,
                                             const std::vector<std::string>& references, const std::string& variant) {
  std::vector<DatasetSpec> datasets = explicit_datasets(data, references, variant);
  if (eval.suite) {
    for (auto& d : suite_datasets(*eval.suite, eval.data_root)) datasets.push_back(d);
  }
  if (datasets.empty()) throw ConfigError("nothing to evaluate: give --data FILE or --suite NAME");
  return datasets;
}

std::vector<SummaryRow> evaluate_datasets(const model::LoadedModel& m, const std::string& checkpoint,
                                          const std::vector<DatasetSpec>& datasets, const EvalConfig& eval,
                                          const EvalOutputs& outputs, Communicator* communicator) {
  const std::string strategy = m.config.strategy.name();
  std::vector<SummaryRow> rows;
  PerInstanceTable instances_table(eval.improving(), eval.searching());
  for (const auto& spec : datasets) {
    if (spec.skip_if_missing && !spec.data.empty() && !file_exists(spec.data)) {
      spdlog::warn("skipped {}: {} does not exist (absent from the published copies)", spec.name, spec.data);
      continue;
    }
    const LoadedDataset ds = load_dataset(spec, m.config.protocol, eval);
    // Said once, when there is something to decode (a bad input stays a one-line error).
    if (rows.empty()) spdlog::info("decoder: {}", model::describe_decoder_arithmetic(eval.fast_attention));
    Progress progress(ds.instances.batch(), 0);
    const auto result = evaluate(*m.model, ds, eval, [&](int64_t done, int64_t total, double mean_gap) {
      std::string line = spec.name + " " + std::to_string(done) + "/" + std::to_string(total);
      if (!std::isnan(mean_gap)) {
        char gap[32];
        std::snprintf(gap, sizeof gap, " gap %.3f%%", mean_gap);
        line += gap;
      }
      progress.update(done, line);
    }, communicator);
    progress.finish();
    SummaryRow row;
    row.backbone = m.config.backbone;
    row.strategy = strategy;
    row.checkpoint = checkpoint;
    row.dataset = spec.name;
    row.variant = ds.variant;
    row.size = ds.instances.size();
    row.augment = eval.aug;
    row.ref_name = ds.references ? spec.ref_name : "";
    if (eval.searching()) {
      row.search = search_method_name(eval.search);
      row.search_budget = eval.search_budget();
      // Under a time budget the iterations reached are the budget's other half.
      if (eval.search_trains() && eval.search_seconds > 0) {
        char reached[64];
        std::snprintf(reached, sizeof reached, "; %.1f reached", result.search_iterations);
        row.search_budget += reached;
      }
    }
    row.gaps = summarize(result.scores);
    row.seconds = result.seconds;
    rows.push_back(row);
    instances_table.add(spec.name, result.scores);
    if (row.gaps.gap_pct) {
      spdlog::info("{}: obj {:.4f}, gap {:.3f}% in {:.1f}s", spec.name, row.gaps.obj, *row.gaps.gap_pct, result.seconds);
    } else {
      spdlog::info("{}: obj {:.4f} (no reference) in {:.1f}s", spec.name, row.gaps.obj, result.seconds);
    }
    if (!outputs.summary_csv.empty()) summary_table(rows).write(outputs.summary_csv);
    if (!outputs.per_instance_csv.empty()) instances_table.write(outputs.per_instance_csv);
  }
  if (rows.empty()) throw DataError("none of the datasets exists under " + eval.data_root);
  return rows;
}

}  // namespace nco::train
