#include "sweep/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>

#include "core/atomic_file.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/strings.h"
#include "problem/env_config.h"
#include "problem/variant.h"
#include "io/gzip.h"
#include "sweep/analysis_report.h"
#include "sweep/point_state.h"
#include "core/stats.h"

namespace nco::sweep {

namespace {

// Columns of nco-eval's summary that describe how long it took, not what it found: left out of
// results.csv so that the same results give the same file.
const std::set<std::string> kTimingColumns{"time_s", "instances_per_s"};

// dataset -> instance index -> per-instance gap (instances with a reference only).
using InstanceGaps = std::map<std::string, std::map<int64_t, double>>;

InstanceGaps parse_instance_gaps(const CsvTable& t) {
  InstanceGaps out;
  const std::size_t ds = t.column("dataset"), idx = t.column("index"), gap = t.column("gap_pct");
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const auto& row = t.row(r);
    const auto i = parse_int(row[idx]);
    const auto g = parse_double(row[gap]);
    if (i && g) out[row[ds]][*i] = *g;
  }
  return out;
}

struct PointData {
  const SweepPoint* point = nullptr;
  PointState state;
  std::optional<CsvTable> gaps;
  InstanceGaps instance_gaps;  ///< from instances.csv, parsed once
};

struct Column {
  std::string dataset, variant;
  bool seen = false;
};

// Mean ± spread of one cell over a row's replicates.
struct Cell {
  std::vector<double> values;
  bool complete = false;  ///< every replicate of the row has a value
  double mean() const { return nco::mean(values); }
  double std() const { return sample_std(values); }
};

// One replicate of a row: its points with the same replicate value (seed). Usually one point;
// single-task rows hold one point per training variant, each evaluated on its own variant.
struct Replicate {
  std::string value;
  std::vector<const PointData*> done;  ///< its finished points
  int64_t planned = 0;
  bool complete() const { return planned > 0 && static_cast<int64_t>(done.size()) == planned; }
};

struct Row {
  std::string label;
  std::vector<Replicate> replicates;  ///< those with at least one finished point
  int64_t planned = 0, done = 0;      ///< the row's points in the sweep, and how many finished
  int64_t parameters = 0;
  std::vector<Cell> cells;            ///< one per column, then avg seen, avg unseen, avg all
};

std::string fixed(double v, int digits = 2) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string human_count(int64_t n) {
  if (n >= 1000000) return fixed(n / 1e6, 2) + "M";
  if (n >= 1000) return fixed(n / 1e3, 1) + "K";
  return std::to_string(n);
}

std::optional<Variant> parse_variant(const std::string& name) {
  try {
    return Variant::parse(name);
  } catch (const std::exception&) {
    return std::nullopt;  // "mixed" and the like: no single variant
  }
}

std::vector<PointData> gather(const Sweep& sweep) {
  std::vector<PointData> out;
  for (const auto& p : sweep.points) {
    PointData d;
    d.point = &p;
    d.state = inspect_point(p.dir, p.fingerprint_text(sweep.eval, sweep.train), sweep.train, sweep.eval.enabled);
    if (d.state.status == PointStatus::Done && sweep.eval.enabled) {
      d.gaps = read_csv(point_files::gaps(p.dir));
      for (const auto& path : {point_files::instances_gz(p.dir), point_files::instances(p.dir)}) {
        if (!file_exists(path)) continue;
        d.instance_gaps = parse_instance_gaps(parse_csv(read_maybe_gzip_file(path), path));
        break;
      }
    }
    out.push_back(std::move(d));
  }
  return out;
}

CsvTable results_table(const Sweep& sweep, const std::vector<PointData>& points) {
  std::vector<std::string> summary_columns;
  for (const auto& d : points) {
    if (!d.gaps) continue;
    for (const auto& h : d.gaps->header()) {
      if (!kTimingColumns.count(h) && std::find(summary_columns.begin(), summary_columns.end(), h) == summary_columns.end()) {
        summary_columns.push_back(h);
      }
    }
  }
  std::vector<std::string> header{"point", "status"};
  for (const auto& a : sweep.axes) header.insert(header.end(), a.keys.begin(), a.keys.end());
  header.insert(header.end(), summary_columns.begin(), summary_columns.end());
  CsvTable table(header);
  for (const auto& d : points) {
    std::vector<std::string> lead{d.point->name, status_name(d.state.status)};
    for (const auto& a : d.point->assignments) lead.push_back(a.display);
    const std::size_t rows = d.gaps ? d.gaps->rows() : 0;
    for (std::size_t r = 0; r < std::max<std::size_t>(rows, 1); ++r) {
      std::vector<std::string> row = lead;
      for (const auto& c : summary_columns) {
        row.push_back(rows > 0 && d.gaps->has_column(c) ? d.gaps->row(r)[d.gaps->column(c)] : "");
      }
      table.add_row(row);
    }
  }
  return table;
}

// The point of a replicate that evaluated `dataset` (the first, if several did).
const PointData* evaluated_by(const Replicate& rep, const std::string& dataset) {
  for (const auto* d : rep.done) {
    if (!d->gaps) continue;
    const std::size_t name = d->gaps->column("dataset");
    for (std::size_t r = 0; r < d->gaps->rows(); ++r) {
      if (d->gaps->row(r)[name] == dataset) return d;
    }
  }
  return nullptr;
}

// The value a table cell shows for one replicate and dataset: the gap, or the mean cost where
// the dataset has no reference (then the column says so).
std::optional<double> replicate_value(const Replicate& rep, const std::string& dataset, const std::string& metric) {
  const PointData* d = evaluated_by(rep, dataset);
  if (!d) return std::nullopt;
  // A point evaluated without --improve has no gap_improved_pct: an empty cell, not an error.
  if (!d->gaps->has_column(metric)) return std::nullopt;
  const std::size_t name = d->gaps->column("dataset"), value = d->gaps->column(metric);
  for (std::size_t r = 0; r < d->gaps->rows(); ++r) {
    if (d->gaps->row(r)[name] == dataset) return parse_double(d->gaps->row(r)[value]);
  }
  return std::nullopt;
}

struct Layout {
  std::vector<Column> columns;  ///< seen first, then unseen, each in order of first appearance
  std::string metric = "gap_pct";
  bool any_seen = false, any_unseen = false;
};

std::vector<Variant> seen_variants(const Sweep& sweep) {
  std::vector<Variant> out;
  auto add = [&](const Variant& v) {
    if (std::find(out.begin(), out.end(), v) == out.end()) out.push_back(v);
  };
  if (!sweep.report.seen.empty()) {
    for (const auto& v : sweep.report.seen) add(Variant::parse(v));
    return out;
  }
  for (const auto& p : sweep.points) {
    for (const auto& v : read_variant_list(p.config, "env.variants", read_env_config(p.config).protocol)) add(v);
  }
  return out;
}

Layout layout(const Sweep& sweep, const std::vector<PointData>& points) {
  Layout l;
  std::vector<Column> all;
  bool any_gap = false;
  for (const auto& d : points) {
    if (!d.gaps) continue;
    const std::size_t name = d.gaps->column("dataset"), variant = d.gaps->column("variant"), gap = d.gaps->column("gap_pct");
    for (std::size_t r = 0; r < d.gaps->rows(); ++r) {
      const auto& row = d.gaps->row(r);
      if (!row[gap].empty()) any_gap = true;
      if (std::none_of(all.begin(), all.end(), [&](const Column& c) { return c.dataset == row[name]; })) {
        all.push_back({row[name], row[variant], false});
      }
    }
  }
  if (!sweep.report.metric.empty()) {
    l.metric = sweep.report.metric;
  } else if (!any_gap) {
    l.metric = "obj";
  }
  const auto seen = seen_variants(sweep);
  for (auto& c : all) {
    const auto v = parse_variant(c.variant);
    c.seen = v && std::find(seen.begin(), seen.end(), *v) != seen.end();
  }
  for (bool want_seen : {true, false}) {
    for (const auto& c : all) {
      if (c.seen == want_seen) l.columns.push_back(c);
    }
  }
  l.any_seen = std::any_of(all.begin(), all.end(), [](const Column& c) { return c.seen; });
  l.any_unseen = std::any_of(all.begin(), all.end(), [](const Column& c) { return !c.seen; });
  return l;
}

enum Group { kSeen, kUnseen, kAll };
const char* group_name(int g) { return g == kSeen ? "seen" : g == kUnseen ? "unseen" : "all"; }
bool in_group(const Column& c, int g) { return g == kAll || (g == kSeen) == c.seen; }

std::vector<Row> build_rows(const Sweep& sweep, const std::vector<PointData>& points, const Layout& l) {
  std::vector<Row> rows;
  for (const auto& label : sweep.rows()) {
    Row row;
    row.label = label;
    std::vector<Replicate> all;
    for (const auto& d : points) {
      if (d.point->row != label) continue;
      ++row.planned;
      auto it = std::find_if(all.begin(), all.end(), [&](const Replicate& r) { return r.value == d.point->replicate; });
      if (it == all.end()) it = all.insert(all.end(), Replicate{d.point->replicate, {}, 0});
      ++it->planned;
      if (d.state.status != PointStatus::Done) continue;
      ++row.done;
      it->done.push_back(&d);
      if (row.parameters == 0 && d.state.record) row.parameters = d.state.record->parameters;
    }
    for (auto& r : all) {
      if (!r.done.empty()) row.replicates.push_back(std::move(r));
    }
    const std::size_t planned_replicates = all.size();
    row.cells.resize(l.columns.size() + 3);
    for (std::size_t c = 0; c < l.columns.size(); ++c) {
      Cell& cell = row.cells[c];
      for (const auto& rep : row.replicates) {
        if (const auto v = replicate_value(rep, l.columns[c].dataset, l.metric)) cell.values.push_back(*v);
      }
      cell.complete = cell.values.size() == planned_replicates;
    }
    // Averages: per replicate over the group's datasets (only where it has all of them), then over replicates.
    for (int g : {kSeen, kUnseen, kAll}) {
      Cell& cell = row.cells[l.columns.size() + g];
      for (const auto& rep : row.replicates) {
        std::vector<double> group;
        bool whole = true;
        for (const auto& col : l.columns) {
          if (!in_group(col, g)) continue;
          const auto v = replicate_value(rep, col.dataset, l.metric);
          if (!v) whole = false;
          else group.push_back(*v);
        }
        if (whole && !group.empty()) cell.values.push_back(mean(group));
      }
      cell.complete = cell.values.size() == planned_replicates;
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

// The lowest mean of each cell column, over rows that have it.
std::vector<std::optional<double>> column_best(const std::vector<Row>& rows, std::size_t n) {
  std::vector<std::optional<double>> best(n);
  for (const auto& r : rows) {
    for (std::size_t c = 0; c < n; ++c) {
      if (r.cells[c].values.empty()) continue;
      if (!best[c] || r.cells[c].mean() < *best[c]) best[c] = r.cells[c].mean();
    }
  }
  return best;
}

int64_t best_count(const Row& row, const std::vector<std::optional<double>>& best, std::size_t datasets) {
  int64_t n = 0;
  for (std::size_t c = 0; c < datasets; ++c) {
    if (!row.cells[c].values.empty() && best[c] && row.cells[c].mean() == *best[c]) ++n;
  }
  return n;
}

struct Comparison {
  std::string row;
  int group = kAll;
  int64_t datasets = 0, instances = 0, better = 0;
  std::optional<BootstrapInterval> interval;
};

// Row vs baseline on the same instances: per instance, each row's gap averaged over its
// replicates; the difference averaged per dataset, then over the group's datasets.
std::vector<Comparison> compare(const Sweep& sweep, const std::vector<Row>& rows, const Layout& l) {
  std::vector<Comparison> out;
  if (!sweep.report.baseline || l.metric != "gap_pct") return out;
  const Row* base = nullptr;
  for (const auto& r : rows) {
    if (r.label == *sweep.report.baseline) base = &r;
  }
  if (!base || base->replicates.empty()) return out;
  auto per_instance = [](const Row& r, const std::string& dataset) {
    // index -> gaps of the replicates that have it
    std::map<int64_t, std::vector<double>> out;
    for (const auto& rep : r.replicates) {
      const PointData* d = evaluated_by(rep, dataset);
      if (!d) continue;
      const auto it = d->instance_gaps.find(dataset);
      if (it == d->instance_gaps.end()) continue;
      for (const auto& [i, g] : it->second) out[i].push_back(g);
    }
    return out;
  };
  for (const auto& r : rows) {
    if (&r == base || r.replicates.empty()) continue;
    for (int g : {kSeen, kUnseen, kAll}) {
      Comparison cmp;
      cmp.row = r.label;
      cmp.group = g;
      PairedStrata strata;
      for (const auto& col : l.columns) {
        if (!in_group(col, g)) continue;
        const auto a = per_instance(r, col.dataset), b = per_instance(*base, col.dataset);
        std::vector<double> diffs;
        for (const auto& [i, ga] : a) {
          const auto it = b.find(i);
          if (ga.size() != r.replicates.size() || it == b.end() || it->second.size() != base->replicates.size()) continue;
          diffs.push_back(mean(ga) - mean(it->second));
        }
        if (diffs.empty()) continue;
        ++cmp.datasets;
        cmp.instances += static_cast<int64_t>(diffs.size());
        if (mean(diffs) < 0) ++cmp.better;
        strata.differences.push_back(std::move(diffs));
      }
      if (cmp.datasets > 0) {
        cmp.interval = paired_bootstrap(strata, sweep.report.bootstrap_resamples, static_cast<uint64_t>(sweep.report.bootstrap_seed));
      }
      out.push_back(cmp);
    }
  }
  return out;
}

std::string signed_fixed(double v) { return (v >= 0 ? "+" : "") + fixed(v); }

// The table's opening paragraph: how many points ran and what a cell holds.
std::string markdown_intro(const Sweep& sweep, const Layout& l, const ReportOutcome& counts) {
  std::string md = "# Sweep `" + sweep.name + "`\n\n";
  md += std::to_string(sweep.points.size()) + " points: " + std::to_string(counts.done) + " done, " + std::to_string(counts.failed) +
        " failed, " + std::to_string(counts.pending) + " not run or unfinished.";
  md += l.metric == "gap_pct" ? " Cells: optimality gap (%) to the reference solutions, as nco-eval computes it (mean of the per-instance gaps)"
         : l.metric == "gap_improved_pct"
             ? " Cells: optimality gap (%) after nco-eval --improve's local search from each decoded tour (eval.improve.*)"
             : " Cells: mean cost" + std::string(sweep.report.metric.empty() ? " (the datasets have no reference solutions)" : "");
  if (!sweep.report.replicate_key.empty()) {
    std::vector<std::string> values;
    for (const auto& a : sweep.axes) {
      for (std::size_t k = 0; k < a.keys.size(); ++k) {
        if (a.keys[k] != sweep.report.replicate_key) continue;
        for (const auto& v : a.values[k]) values.push_back(v);
      }
    }
    md += "; mean ± sample std over `" + sweep.report.replicate_key + "` = " + join(values, ", ");
  }
  md += ". * = a variant seen in training. Bold: the best per column. Best: the datasets on which the row is best.\n\n";
  return md;
}

// The groups the table averages over: seen and unseen where both occur, and all of them.
std::vector<int> average_groups(const Layout& l) {
  std::vector<int> groups;
  if (l.any_seen) groups.push_back(kSeen);
  if (l.any_unseen) groups.push_back(kUnseen);
  if (l.any_seen && l.any_unseen) groups.push_back(kAll);
  return groups;
}

std::string markdown_header_row(const std::vector<std::string>& header, std::size_t left_aligned) {
  std::string md = "| " + join(header, " | ") + " |\n|";
  for (std::size_t i = 0; i < header.size(); ++i) md += i < left_aligned ? ":---|" : "---:|";
  return md + "\n";
}

// One row per configuration: mean ± std per dataset and per group, the best bold.
std::string markdown_results(const Layout& l, const std::vector<Row>& rows, const std::vector<int>& groups) {
  const std::size_t n = l.columns.size();
  const auto best = column_best(rows, n + 3);
  std::vector<std::string> header{"Configuration", "Params"};
  for (const auto& c : l.columns) header.push_back(c.dataset + (c.seen ? "*" : ""));
  for (int g : groups) header.push_back(std::string("Avg ") + group_name(g));
  header.push_back("Best");
  std::string md = markdown_header_row(header, 1);
  auto cell_text = [&](const Row& r, std::size_t c) -> std::string {
    const Cell& cell = r.cells[c];
    if (cell.values.empty()) return "–";
    std::string t = fixed(cell.mean());
    if (cell.values.size() > 1) t += " ± " + fixed(cell.std());
    if (!cell.complete) t += " (n=" + std::to_string(cell.values.size()) + ")";
    if (best[c] && cell.mean() == *best[c]) t = "**" + t + "**";
    return t;
  };
  for (const auto& r : rows) {
    std::string label = r.label;
    if (r.done < r.planned) {
      label += " (" + std::to_string(r.done) + "/" + std::to_string(r.planned) + " done)";
    }
    std::vector<std::string> cells{label, r.parameters > 0 ? human_count(r.parameters) : "–"};
    for (std::size_t c = 0; c < n; ++c) cells.push_back(cell_text(r, c));
    for (int g : groups) cells.push_back(cell_text(r, n + g));
    cells.push_back(std::to_string(best_count(r, best, n)) + "/" + std::to_string(n));
    md += "| " + join(cells, " | ") + " |\n";
  }
  return md;
}

// The paired comparison of every row with the baseline, per group, with its interval.
std::string markdown_comparison(const Sweep& sweep, const std::vector<Row>& rows, const std::vector<Comparison>& comparisons,
                                const std::vector<int>& groups) {
  std::string md = "\n## Paired comparison with `" + *sweep.report.baseline + "`\n\n";
  md += "Mean per-instance gap difference, row − " + *sweep.report.baseline +
        ", in percentage points, on the same instances (each row's gaps averaged over its replicates), averaged per dataset "
        "and then over the datasets, so it is the difference of the Avg columns; in brackets the stratified bootstrap 95% "
        "interval (" + std::to_string(sweep.report.bootstrap_resamples) + " resamples, seed " +
        std::to_string(sweep.report.bootstrap_seed) + "). Negative: the row is better. Better on: the datasets where the "
        "row's mean gap is lower.\n\n";
  std::vector<std::string> h{"Configuration"};
  for (int g : groups) h.push_back(std::string("Δ Avg ") + group_name(g));
  h.push_back("Better on");
  md += markdown_header_row(h, 1);
  for (const auto& r : rows) {
    std::vector<std::string> cells{r.label};
    std::string better = "–";
    bool any = false;
    for (int g : groups) {
      for (const auto& c : comparisons) {
        if (c.row != r.label || c.group != g) continue;
        any = true;
        cells.push_back(c.interval ? signed_fixed(c.interval->estimate) + " [" + signed_fixed(c.interval->low) + ", " +
                                         signed_fixed(c.interval->high) + "]"
                                   : "–");
      }
    }
    for (const auto& c : comparisons) {
      if (c.row == r.label && c.group == kAll) better = std::to_string(c.better) + "/" + std::to_string(c.datasets);
    }
    if (!any) continue;
    cells.push_back(better);
    md += "| " + join(cells, " | ") + " |\n";
  }
  return md;
}

std::string markdown(const Sweep& sweep, const std::vector<PointData>& points, const Layout& l, const std::vector<Row>& rows,
                     const std::vector<Comparison>& comparisons, const ReportOutcome& counts) {
  std::string md = markdown_intro(sweep, l, counts);
  if (l.columns.empty()) return md + "No point has results yet.\n";
  const auto groups = average_groups(l);
  md += markdown_results(l, rows, groups);
  if (!comparisons.empty()) md += markdown_comparison(sweep, rows, comparisons, groups);
  std::vector<std::string> failed;
  for (const auto& d : points) {
    if (d.state.status == PointStatus::Failed) failed.push_back("`" + d.point->name + "`: " + d.state.error);
  }
  if (!failed.empty()) md += "\nFailed points:\n\n- " + join(failed, "\n- ") + "\n";
  return md;
}

CsvTable numbers_table(const Layout& l, const std::vector<Row>& rows) {
  const std::size_t n = l.columns.size();
  const auto best = column_best(rows, n + 3);
  std::vector<std::string> header{"row", "points", "done", "parameters"};
  std::vector<std::string> names;
  for (const auto& c : l.columns) names.push_back(c.dataset);
  names.insert(names.end(), {"avg_seen", "avg_unseen", "avg_all"});
  for (const auto& name : names) header.insert(header.end(), {name, name + "_std"});
  header.push_back("best");
  CsvTable table(header);
  for (const auto& r : rows) {
    std::vector<std::string> row{r.label, std::to_string(r.planned), std::to_string(r.done), std::to_string(r.parameters)};
    for (std::size_t c = 0; c < n + 3; ++c) {
      const Cell& cell = r.cells[c];
      row.push_back(cell.values.empty() ? "" : format_double(cell.mean()));
      row.push_back(cell.values.empty() ? "" : format_double(cell.std()));
    }
    row.push_back(std::to_string(best_count(r, best, n)));
    table.add_row(row);
  }
  return table;
}

CsvTable comparison_table(const Sweep& sweep, const std::vector<Comparison>& comparisons) {
  CsvTable table({"row", "baseline", "group", "datasets", "instances", "delta_pp", "ci_low", "ci_high", "better", "resamples"});
  for (const auto& c : comparisons) {
    if (!c.interval) continue;
    table.add_row({c.row, *sweep.report.baseline, group_name(c.group), std::to_string(c.datasets), std::to_string(c.instances),
                   format_double(c.interval->estimate), format_double(c.interval->low), format_double(c.interval->high),
                   std::to_string(c.better), std::to_string(c.interval->resamples)});
  }
  return table;
}

}  // namespace

ReportOutcome write_report(const Sweep& sweep) {
  std::filesystem::create_directories(sweep.dir);
  const std::vector<PointData> points = gather(sweep);
  ReportOutcome out;
  for (const auto& d : points) {
    if (d.state.status == PointStatus::Done) ++out.done;
    else if (d.state.status == PointStatus::Failed) ++out.failed;
    else ++out.pending;
  }
  const Layout l = layout(sweep, points);
  const std::vector<Row> rows = build_rows(sweep, points, l);
  const std::vector<Comparison> comparisons = compare(sweep, rows, l);
  out.markdown = markdown(sweep, points, l, rows, comparisons, out);

  auto file = [&](const std::string& name) {
    out.files.push_back(sweep.dir + "/" + name);
    return out.files.back();
  };
  results_table(sweep, points).write(file("results.csv"));
  write_file_atomic(file("table.md"), out.markdown);
  numbers_table(l, rows).write(file("table.csv"));
  if (sweep.report.baseline) comparison_table(sweep, comparisons).write(file("comparison.csv"));
  for (const auto& f : write_analysis_report(sweep)) out.files.push_back(f);
  return out;
}

}  // namespace nco::sweep
