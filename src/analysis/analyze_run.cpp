#include "analysis/analyze_run.h"

#include <torch/types.h>

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "analysis/heatmap.h"
#include "analysis/mask_stats.h"
#include "analysis/similarity.h"
#include "eval/evaluator.h"
#include "core/stats.h"
#include "runtime/thread_layout.h"

namespace fs = std::filesystem;

namespace nco::train {

namespace {

bool file_name_safe(const std::string& s) { return !s.empty() && file_safe_name(s) == s && s != "." && s != ".."; }

std::string number(double v) { return std::isnan(v) ? "" : format_double(v); }

std::string fixed(double v, int digits) {
  if (std::isnan(v)) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// The mean and sample spread of the defined values.
std::pair<double, double> spread(const std::vector<double>& values) {
  std::vector<double> defined;
  for (double v : values) {
    if (!std::isnan(v)) defined.push_back(v);
  }
  if (defined.empty()) return {std::nan(""), std::nan("")};
  return {nco::mean(defined), nco::sample_std(defined)};
}

// How many instances to load so that both the heatmap instance and the summary's are there.
EvalConfig loading(EvalConfig eval, int64_t needed) {
  eval.num = needed;
  return eval;
}

Protocol protocol_of(const std::vector<StudiedModel>& models, Protocol fallback) {
  if (models.empty()) return fallback;
  const Protocol p = models.front().model.config.protocol;
  for (const auto& m : models) {
    if (m.model.config.protocol != p) {
      throw ConfigError("the models read different protocols (" + models.front().label + ": " + protocol_name(p) + ", " + m.label +
                        ": " + protocol_name(m.model.config.protocol) + "): analyse them separately");
    }
  }
  return p;
}

EnvOptions env_options(const EvalConfig& eval, const LoadedDataset& data) {
  EnvOptions o;
  o.pomo_size = eval.pomo_size;
  o.cost_rounding_scale = data.cost_rounding_scale;
  return o;
}

std::vector<SimilarityStats> statistics_in_chunks(model::RoutingModelImpl& model, const Instance& instances,
                                                  const SimilarityOptions& options, int64_t batch, int threads) {
  const int64_t total = instances.batch(), chunk = std::max<int64_t>(1, batch);
  const int64_t tasks = (total + chunk - 1) / chunk;
  const bool independent = model::eval_chunks_independent(model.config());
  const int workers = independent ? static_cast<int>(std::min<int64_t>(worker_count(threads), tasks)) : 1;
  std::vector<std::shared_ptr<model::RoutingModelImpl>> replicas(static_cast<std::size_t>(std::max(workers, 1)));
  for (std::size_t w = 1; w < replicas.size(); ++w) replicas[w] = model::replicate(model);
  std::vector<SimilarityStats> out(static_cast<std::size_t>(total));
  run_tasks(tasks, workers, [&](int64_t task, int worker) {
    model::RoutingModelImpl& m = worker == 0 ? model : *replicas[static_cast<std::size_t>(worker)];
    const int64_t begin = task * chunk, end = std::min(total, begin + chunk);
    const auto part = similarity_statistics(m, instances.slice(begin, end), options);
    std::copy(part.begin(), part.end(), out.begin() + begin);
  });
  return out;
}

void write_matrix_csv(const std::string& path, const SimilarityMatrix& m) {
  std::vector<std::string> header{"row", "customer"};
  for (int64_t c : m.customers) header.push_back(std::to_string(c));
  CsvTable t(header);
  for (int64_t r = 0; r < m.n(); ++r) {
    std::vector<std::string> row{std::to_string(r), std::to_string(m.customers[static_cast<std::size_t>(r)])};
    for (int64_t c = 0; c < m.n(); ++c) row.push_back(number(m.at(r, c)));
    t.add_row(row);
  }
  t.write(path);
}

}  // namespace

std::string file_safe_name(const std::string& name) {
  std::string out = name;
  for (char& c : out) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) c = '_';
  }
  return out.empty() || out == "." || out == ".." ? "dataset" : out;
}

std::vector<std::string> model_labels(const std::vector<model::ModelConfig>& models, const std::vector<std::string>& given) {
  if (!given.empty()) {
    if (given.size() != models.size()) {
      throw ConfigError(std::to_string(given.size()) + " labels for " + std::to_string(models.size()) + " models: give one --label per --checkpoint");
    }
    std::set<std::string> seen;
    for (const auto& l : given) {
      if (!file_name_safe(l)) throw ConfigError("label '" + l + "': use letters, digits, '-', '_' and '.' only (it names files)");
      if (!seen.insert(l).second) throw ConfigError("label '" + l + "' is given twice");
    }
    return given;
  }
  std::vector<std::string> out;
  std::map<std::string, int> uses;
  for (const auto& m : models) {
    const std::string base = file_safe_name(m.backbone + "-" + m.strategy.name());
    const int k = ++uses[base];
    out.push_back(k == 1 ? base : base + "_" + std::to_string(k));
  }
  return out;
}

const std::vector<std::string>& similarity_quantities() {
  static const std::vector<std::string> names{"unvisited", "chosen", "chosen_rank", "chosen_rank_fraction", "feasible", "hidden"};
  return names;
}

namespace {

// The similarity heatmap of instance job.index of `data` (one panel per model), its matrices and tours.
void write_heatmap(const SimilarityJob& job, const DatasetSpec& spec, const LoadedDataset& data, const SimilarityOptions& options,
                   const std::string& dir) {
  if (job.index >= data.instances.batch()) {
    throw ConfigError("index " + std::to_string(job.index) + ": " + spec.name + " has " + std::to_string(data.instances.batch()) +
                      " instances from offset " + std::to_string(job.eval.offset));
  }
  fs::create_directories(dir);
  const Instance one = data.instances.slice(job.index, job.index + 1);
  std::vector<SimilarityMatrix> matrices;
  CsvTable tours({"model", "checkpoint", "instance", "start", "cost", "tour"});
  for (const auto& m : job.models) {
    matrices.push_back(similarity_matrix(*m.model.model, one, options));
    const SimilarityMatrix& s = matrices.back();
    write_matrix_csv(dir + "/similarity_" + m.label + ".csv", s);
    std::vector<std::string> nodes;
    for (int64_t v : s.tour) nodes.push_back(std::to_string(v));
    tours.add_row({m.label, m.checkpoint, std::to_string(data.first_index + job.index), std::to_string(s.start),
                   format_double(s.cost), join(nodes, " ")});
  }
  std::vector<HeatmapPanel> panels;
  for (std::size_t i = 0; i < matrices.size(); ++i) {
    panels.push_back({job.models[i].label + " " + spec.name + " COST " + fixed(matrices[i].cost, 3), &matrices[i]});
  }
  char caption[256];
  std::snprintf(caption, sizeof caption,
                "INSTANCE %lld; S = EXP(-%g |H_C - H_I|^2); ROW T: THE STEP CHOOSING THE T-TH CUSTOMER; COLUMNS: CUSTOMERS; TOUR ORDER; WHITE: VISITED",
                static_cast<long long>(data.first_index + job.index), job.gamma);
  write_png(dir + "/heatmap.png", similarity_heatmap(panels, caption));
  tours.write(dir + "/tours.csv");
  spdlog::info("{}: heatmap of instance {} in {}/heatmap.png", spec.name, data.first_index + job.index, dir);
}

}  // namespace

std::vector<SimilaritySummaryRow> run_similarity(const SimilarityJob& job) {
  if (job.models.empty()) throw ConfigError("no model to analyse");
  if (job.index < 0) throw ConfigError("index " + std::to_string(job.index) + " must be >= 0");
  const Protocol protocol = protocol_of(job.models, Protocol::Mvmoe);
  std::vector<SimilaritySummaryRow> rows;
  fs::create_directories(job.out_dir);
  for (const auto& spec : job.datasets) {
    if (!spec.data.empty() && spec.skip_if_missing && !file_exists(spec.data)) {
      spdlog::warn("{}: {} is not in the public copies; skipped", spec.name, spec.data);
      continue;
    }
    const int64_t needed = std::max(job.heatmaps ? job.index + 1 : 0, job.summary_num);
    const LoadedDataset data = load_dataset(spec, protocol, loading(job.eval, needed));
    SimilarityOptions options;
    options.gamma = job.gamma;
    options.start = job.start;
    options.env = env_options(job.eval, data);
    options.seed = static_cast<uint64_t>(job.eval.seed);
    const std::string dir = job.out_dir + "/" + file_safe_name(spec.name);
    if (job.heatmaps) write_heatmap(job, spec, data, options, dir);
    if (job.summary_num <= 0) continue;
    const Instance instances = data.instances.slice(0, std::min(job.summary_num, data.instances.batch()));
    for (const auto& m : job.models) {
      const auto stats = statistics_in_chunks(*m.model.model, instances, options, job.batch, job.eval.threads);
      SimilaritySummaryRow row;
      row.dataset = spec.name;
      row.variant = data.variant;
      row.model = m.label;
      row.checkpoint = m.checkpoint;
      row.instances = static_cast<int64_t>(stats.size());
      std::vector<std::vector<double>> columns(similarity_quantities().size());
      std::vector<double> costs;
      for (const auto& s : stats) {
        const double values[] = {s.unvisited, s.chosen, s.chosen_rank, s.chosen_rank_fraction, s.feasible, s.hidden};
        for (std::size_t k = 0; k < columns.size(); ++k) columns[k].push_back(values[k]);
        costs.push_back(s.cost);
      }
      row.cost = spread(costs).first;
      for (const auto& c : columns) {
        const auto [mean, std] = spread(c);
        row.mean.push_back(mean);
        row.std.push_back(std);
      }
      rows.push_back(row);
      spdlog::info("{} {}: mean similarity to the unvisited {} (chosen {}, rank fraction {}) over {} instances", spec.name, m.label,
                   fixed(row.mean[0], 4), fixed(row.mean[1], 4), fixed(row.mean[3], 3), row.instances);
    }
    similarity_summary_csv(rows).write(job.out_dir + "/similarity_summary.csv");
    write_file_atomic(job.out_dir + "/similarity_summary.md", similarity_summary_markdown(rows));
  }
  return rows;
}

CsvTable similarity_summary_csv(const std::vector<SimilaritySummaryRow>& rows) {
  std::vector<std::string> header{"dataset", "variant", "model", "checkpoint", "instances", "cost"};
  for (const auto& q : similarity_quantities()) {
    header.push_back(q + "_mean");
    header.push_back(q + "_std");
  }
  CsvTable t(header);
  for (const auto& r : rows) {
    std::vector<std::string> f{r.dataset, r.variant, r.model, r.checkpoint, std::to_string(r.instances), number(r.cost)};
    for (std::size_t k = 0; k < r.mean.size(); ++k) {
      f.push_back(number(r.mean[k]));
      f.push_back(number(r.std[k]));
    }
    t.add_row(f);
  }
  return t;
}

std::string similarity_summary_markdown(const std::vector<SimilaritySummaryRow>& rows) {
  std::string out =
      "Gaussian similarity S between the decoder's state embedding and the node embeddings, along each model's best greedy tour "
      "(mean ± std over instances of the per-step means; rank fraction 0 = the chosen customer is the most similar unvisited one).\n\n"
      "| dataset | model | instances | S unvisited | S chosen | rank of chosen | rank fraction | S feasible | S hidden |\n"
      "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    out += "| " + r.dataset + " | " + r.model + " | " + std::to_string(r.instances);
    for (std::size_t k = 0; k < r.mean.size(); ++k) {
      const int digits = k == 2 ? 2 : 4;
      out += " | " + fixed(r.mean[k], digits) + " ± " + fixed(r.std[k], digits);
    }
    out += " |\n";
  }
  return out;
}

std::vector<MaskSummaryRow> run_masks(const MaskJob& job) {
  const Protocol protocol = protocol_of(job.models, job.protocol);
  if (!job.reference_tours && job.models.empty()) throw ConfigError("nothing to study: give reference solutions or a model");
  std::vector<MaskSummaryRow> rows;
  if (!job.out_dir.empty()) fs::create_directories(job.out_dir);
  const auto summarise = [&](const LoadedDataset& data, const std::string& tours_label, const at::Tensor& tours) {
    const MaskReport report = mask_statistics(data.instances, tours, env_options(job.eval, data));
    MaskSummaryRow row;
    row.dataset = data.spec.name;
    row.variant = data.variant;
    row.tours = tours_label;
    row.instances = static_cast<int64_t>(report.instances.size());
    std::vector<double> fraction, unvisited, hidden;
    std::vector<std::vector<double>> by_rule(report.rules.size());
    for (const auto& s : report.instances) {
      row.states += s.states;
      fraction.push_back(s.hidden_fraction);
      unvisited.push_back(s.unvisited);
      hidden.push_back(s.hidden);
      for (std::size_t k = 0; k < by_rule.size(); ++k) by_rule[k].push_back(s.rule_fraction[k]);
    }
    std::tie(row.hidden_fraction, row.hidden_fraction_std) = spread(fraction);
    row.unvisited = spread(unvisited).first;
    row.hidden = spread(hidden).first;
    for (std::size_t k = 0; k < by_rule.size(); ++k) row.rules.emplace_back(report.rules[k], spread(by_rule[k]).first);
    spdlog::info("{} ({} tours): {} of the unvisited customers hidden per step on average", row.dataset, tours_label,
                 fixed(row.hidden_fraction, 4));
    rows.push_back(row);
  };
  for (const auto& spec : job.datasets) {
    if (!spec.data.empty() && spec.skip_if_missing && !file_exists(spec.data)) {
      spdlog::warn("{}: {} is not in the public copies; skipped", spec.name, spec.data);
      continue;
    }
    const LoadedDataset data = load_dataset(spec, protocol, job.eval);
    if (job.reference_tours) {
      if (data.references) {
        summarise(data, "reference", tour_rows(*data.references));
      } else if (job.models.empty()) {
        throw ConfigError(spec.name + ": no reference solutions (give --reference, or --checkpoint to study a model's tours)");
      }
    }
    for (const auto& m : job.models) {
      summarise(data, m.label, best_greedy_tours(*m.model.model, data.instances, env_options(job.eval, data), static_cast<uint64_t>(job.eval.seed)));
    }
    if (!job.out_dir.empty()) {
      mask_summary_csv(rows).write(job.out_dir + "/masks.csv");
      write_file_atomic(job.out_dir + "/masks.md", mask_summary_markdown(rows));
    }
  }
  return rows;
}

namespace {

std::vector<std::string> rule_columns(const std::vector<MaskSummaryRow>& rows) {
  std::vector<std::string> rules;
  for (const auto& r : rows) {
    for (const auto& [rule, value] : r.rules) {
      if (std::find(rules.begin(), rules.end(), rule) == rules.end()) rules.push_back(rule);
    }
  }
  return rules;
}

double rule_value(const MaskSummaryRow& row, const std::string& rule) {
  for (const auto& [name, value] : row.rules) {
    if (name == rule) return value;
  }
  return std::nan("");
}

}  // namespace

CsvTable mask_summary_csv(const std::vector<MaskSummaryRow>& rows) {
  const auto rules = rule_columns(rows);
  std::vector<std::string> header{"dataset", "variant", "tours", "instances", "states", "hidden_fraction", "hidden_fraction_std",
                                  "unvisited", "hidden"};
  for (const auto& r : rules) header.push_back("hidden_by_" + r);
  CsvTable t(header);
  for (const auto& r : rows) {
    std::vector<std::string> f{r.dataset, r.variant, r.tours, std::to_string(r.instances), std::to_string(r.states),
                               number(r.hidden_fraction), number(r.hidden_fraction_std), number(r.unvisited), number(r.hidden)};
    for (const auto& rule : rules) f.push_back(number(rule_value(r, rule)));
    t.add_row(f);
  }
  return t;
}

std::string mask_summary_markdown(const std::vector<MaskSummaryRow>& rows) {
  const auto rules = rule_columns(rows);
  std::string out =
      "Share of the unvisited customers the feasibility mask hides at each decision (what PRE's attention loses and FGE's keeps), "
      "mean over the states of a tour, then over instances (± std over instances); by rule: a node may be hidden by several.\n\n"
      "| dataset | tours | instances | hidden | unvisited / step | hidden / step";
  for (const auto& r : rules) out += " | " + r;
  out += " |\n|---|---|---|---|---|---";
  for (std::size_t k = 0; k <= rules.size(); ++k) out += "|---";
  out += "|\n";
  for (const auto& r : rows) {
    out += "| " + r.dataset + " | " + r.tours + " | " + std::to_string(r.instances) + " | " + fixed(100 * r.hidden_fraction, 1) +
           "% ± " + fixed(100 * r.hidden_fraction_std, 1) + " | " + fixed(r.unvisited, 1) + " | " + fixed(r.hidden, 1);
    for (const auto& rule : rules) {
      const double v = rule_value(r, rule);
      out += " | " + (std::isnan(v) ? std::string("-") : fixed(100 * v, 1) + "%");
    }
    out += " |\n";
  }
  return out;
}

}  // namespace nco::train
