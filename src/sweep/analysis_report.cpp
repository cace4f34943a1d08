#include "sweep/analysis_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "core/atomic_file.h"
#include "core/csv.h"
#include "core/strings.h"
#include "sweep/point_state.h"
#include "core/stats.h"

namespace nco::sweep {

namespace {

// The similarity summary columns the report shows, with their headings.
const std::vector<std::pair<std::string, std::string>> kQuantities{
    {"unvisited_mean", "S unvisited"}, {"chosen_mean", "S chosen"}, {"chosen_rank_fraction_mean", "rank fraction"},
    {"feasible_mean", "S feasible"},   {"hidden_mean", "S hidden"}};

std::string decimals(double v, int digits) {
  if (std::isnan(v)) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string number(double v) { return std::isnan(v) ? "" : format_double(v); }

double value_at(const CsvTable& t, std::size_t row, const std::string& column) {
  if (!t.has_column(column)) return std::nan("");
  const auto v = parse_double(t.row(row)[t.column(column)]);
  return v ? *v : std::nan("");
}

// Values of one cell over a row's replicates.
struct Samples {
  std::vector<double> values;
  void add(double v) {
    if (!std::isnan(v)) values.push_back(v);
  }
  double mean() const { return values.empty() ? std::nan("") : nco::mean(values); }
  double std() const { return values.size() < 2 ? std::nan("") : sample_std(values); }
};

std::string mean_pm(const Samples& s, int digits) {
  if (s.values.empty()) return "-";
  return s.values.size() < 2 ? decimals(s.mean(), digits) : decimals(s.mean(), digits) + " ± " + decimals(s.std(), digits);
}

// "| a | b |\n|---|---|\n"
std::string markdown_head(const std::vector<std::string>& headings) {
  std::string head = "|", rule = "|";
  for (const auto& h : headings) {
    head += " " + h + " |";
    rule += "---|";
  }
  return head + "\n" + rule + "\n";
}

// Writes NAME.csv and NAME.md into the sweep directory and lists them in `files`.
void write_table(const Sweep& sweep, const std::string& name, const CsvTable& csv, const std::string& md,
                 std::vector<std::string>& files) {
  csv.write(sweep.dir + "/" + name + ".csv");
  write_file_atomic(sweep.dir + "/" + name + ".md", md);
  files.push_back(sweep.dir + "/" + name + ".csv");
  files.push_back(sweep.dir + "/" + name + ".md");
}

template <typename T>
void note_order(std::vector<T>& order, const T& v) {
  if (std::find(order.begin(), order.end(), v) == order.end()) order.push_back(v);
}

}  // namespace

bool analysis_pending(const Sweep& sweep, const SweepPoint& point) {
  return sweep.analyze.enabled && !analysis_current(point.dir, sweep.analyze.fingerprint_text());
}

namespace {

// What the done points' analysis stages wrote, by row and dataset, in first-seen order.
struct AnalysisData {
  std::vector<std::string> rows, datasets, mask_datasets;
  std::map<std::pair<std::string, std::string>, std::vector<Samples>> similarity;  // (row, dataset) -> per quantity
  std::map<std::pair<std::string, std::string>, Samples> hidden;                   // (row, dataset) -> hidden fraction
  std::map<std::string, double> reference_hidden;                                  // dataset -> along the references
};

AnalysisData collect_analysis(const Sweep& sweep) {
  AnalysisData a;
  for (const auto& p : sweep.points) {
    const auto record = read_point_record(p.dir);
    if (!record || record->status != "done") continue;
    const std::string dir = point_files::analysis(p.dir);
    if (file_exists(dir + "/similarity_summary.csv")) {
      const CsvTable t = read_csv(dir + "/similarity_summary.csv");
      for (std::size_t r = 0; r < t.rows(); ++r) {
        const std::string dataset = t.row(r)[t.column("dataset")];
        note_order(a.rows, p.row);
        note_order(a.datasets, dataset);
        auto& cells = a.similarity[{p.row, dataset}];
        cells.resize(kQuantities.size());
        for (std::size_t q = 0; q < kQuantities.size(); ++q) cells[q].add(value_at(t, r, kQuantities[q].first));
      }
    }
    if (file_exists(dir + "/masks.csv")) {
      const CsvTable t = read_csv(dir + "/masks.csv");
      for (std::size_t r = 0; r < t.rows(); ++r) {
        const std::string dataset = t.row(r)[t.column("dataset")];
        note_order(a.mask_datasets, dataset);
        const double v = value_at(t, r, "hidden_fraction");
        if (t.row(r)[t.column("tours")] == "reference") {
          a.reference_hidden.emplace(dataset, v);
        } else {
          note_order(a.rows, p.row);
          a.hidden[{p.row, dataset}].add(v);
        }
      }
    }
  }
  return a;
}

void write_similarity_table(const Sweep& sweep, const AnalysisData& a, std::vector<std::string>& files) {
  std::vector<std::string> header{"row", "dataset"}, headings{"row", "dataset"};
  for (const auto& [column, heading] : kQuantities) {
    header.push_back(column);
    header.push_back(column + "_std");
    headings.push_back(heading);
  }
  std::string md =
      "Gaussian similarity between the decoder's state embedding and the node embeddings along each model's best greedy tour "
      "(nco-analyze similarity; per point the mean over instances, here mean ± std over the row's replicates).\n\n" +
      markdown_head(headings);
  CsvTable csv(header);
  for (const auto& dataset : a.datasets) {
    for (const auto& row : a.rows) {
      const auto it = a.similarity.find({row, dataset});
      if (it == a.similarity.end()) continue;
      std::vector<std::string> fields{row, dataset};
      md += "| " + row + " | " + dataset;
      for (const auto& s : it->second) {
        fields.push_back(number(s.mean()));
        fields.push_back(number(s.std()));
        md += " | " + mean_pm(s, 4);
      }
      md += " |\n";
      csv.add_row(fields);
    }
  }
  write_table(sweep, "similarity", csv, md, files);
}

void write_mask_table(const Sweep& sweep, const AnalysisData& a, std::vector<std::string>& files) {
  std::vector<std::string> header{"dataset", "reference"};
  header.insert(header.end(), a.rows.begin(), a.rows.end());
  std::string md =
      "Share of the unvisited customers the feasibility mask hides per decision (what PRE's attention loses and FGE's keeps; "
      "nco-analyze masks), along the reference solutions and along each row's model tours (mean ± std over replicates).\n\n" +
      markdown_head(header);
  CsvTable csv(header);
  for (const auto& dataset : a.mask_datasets) {
    const auto ref = a.reference_hidden.find(dataset);
    const double r = ref == a.reference_hidden.end() ? std::nan("") : ref->second;
    std::vector<std::string> fields{dataset, number(r)};
    md += "| " + dataset + " | " + (std::isnan(r) ? std::string("-") : decimals(100 * r, 1) + "%");
    for (const auto& row : a.rows) {
      const auto it = a.hidden.find({row, dataset});
      Samples pct;
      if (it != a.hidden.end()) {
        for (double v : it->second.values) pct.add(100 * v);
      }
      fields.push_back(number(pct.mean() / 100));
      md += " | " + (pct.values.empty() ? std::string("-") : mean_pm(pct, 1) + "%");
    }
    md += " |\n";
    csv.add_row(fields);
  }
  write_table(sweep, "masks", csv, md, files);
}

}  // namespace

std::vector<std::string> write_analysis_report(const Sweep& sweep) {
  const AnalysisData a = collect_analysis(sweep);
  std::vector<std::string> files;
  if (!a.similarity.empty()) write_similarity_table(sweep, a, files);
  if (!a.hidden.empty() || !a.reference_hidden.empty()) write_mask_table(sweep, a, files);
  return files;
}

}  // namespace nco::sweep
