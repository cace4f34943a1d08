#include "config/eval_report.h"

#include <algorithm>
#include <cstdio>

#include "core/strings.h"

namespace nco::train {

namespace {

std::string opt(const std::optional<double>& v) { return v ? format_double(*v) : ""; }

bool any_improved(const std::vector<SummaryRow>& rows) {
  return std::any_of(rows.begin(), rows.end(), [](const SummaryRow& r) { return r.gaps.obj_improved.has_value(); });
}

bool any_searched(const std::vector<SummaryRow>& rows) {
  return std::any_of(rows.begin(), rows.end(), [](const SummaryRow& r) { return !r.search.empty(); });
}

std::string significant(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

CsvTable summary_table(const std::vector<SummaryRow>& rows) {
  std::vector<std::string> header{"backbone", "strategy", "checkpoint", "dataset", "variant", "size", "instances", "augment",
                                  "obj", "ref_obj", "gap_pct", "ref_name", "time_s", "instances_per_s", "obj_noaug",
                                  "gap_noaug_pct", "ref_missing", "ref_refused", "gap_accepted_pct"};
  const bool improved = any_improved(rows);
  if (improved) header.insert(header.end(), {"obj_improved", "gap_improved_pct"});
  const bool searched = any_searched(rows);
  if (searched) header.insert(header.end(), {"search", "search_budget", "s_per_instance", "obj_greedy", "gap_greedy_pct"});
  CsvTable t(header);
  for (const auto& r : rows) {
    const double rate = r.seconds > 0 ? static_cast<double>(r.gaps.instances) / r.seconds : 0.0;
    std::vector<std::string> row{r.backbone, r.strategy, r.checkpoint, r.dataset, r.variant, std::to_string(r.size),
                                 std::to_string(r.gaps.instances), std::to_string(r.augment), format_double(r.gaps.obj),
                                 opt(r.gaps.ref_obj), opt(r.gaps.gap_pct), r.ref_name, fixed(r.seconds, 3),
                                 significant(rate, 4), format_double(r.gaps.obj_noaug), opt(r.gaps.gap_noaug_pct),
                                 std::to_string(r.gaps.reference_missing),
                                 r.gaps.references_checked ? std::to_string(r.gaps.reference_refused) : "",
                                 opt(r.gaps.gap_accepted_pct)};
    if (improved) row.insert(row.end(), {opt(r.gaps.obj_improved), opt(r.gaps.gap_improved_pct)});
    if (searched) {
      const double per_instance = r.gaps.instances > 0 ? r.seconds / static_cast<double>(r.gaps.instances) : 0.0;
      row.insert(row.end(), {r.search.empty() ? "none" : r.search, r.search_budget, significant(per_instance, 4),
                             opt(r.gaps.obj_greedy), opt(r.gaps.gap_greedy_pct)});
    }
    t.add_row(row);
  }
  return t;
}

namespace {

std::vector<std::string> per_instance_header(bool improved, bool searched) {
  std::vector<std::string> h{"dataset", "index", "obj", "ref_obj", "gap_pct", "obj_noaug", "gap_noaug_pct", "ref_refused"};
  if (improved) h.insert(h.end(), {"obj_improved", "gap_improved_pct"});
  if (searched) h.insert(h.end(), {"obj_greedy", "gap_greedy_pct"});
  return h;
}

}  // namespace

PerInstanceTable::PerInstanceTable(bool improved, bool searched)
    : improved_(improved), searched_(searched), table_(per_instance_header(improved, searched)) {}

void PerInstanceTable::add(const std::string& dataset, const std::vector<InstanceScore>& scores) {
  for (const auto& s : scores) {
    std::vector<std::string> row{dataset, std::to_string(s.index), format_double(s.obj), opt(s.ref),
                                 s.ref ? format_double(gap_pct(s.obj, *s.ref)) : "", format_double(s.obj_noaug),
                                 s.ref ? format_double(gap_pct(s.obj_noaug, *s.ref)) : "",
                                 s.ref_checked ? (s.ref_refused ? "1" : "0") : ""};
    if (improved_) {
      row.push_back(opt(s.obj_improved));
      row.push_back(s.ref && s.obj_improved ? format_double(gap_pct(*s.obj_improved, *s.ref)) : "");
    }
    if (searched_) {
      row.push_back(opt(s.obj_greedy));
      row.push_back(s.ref && s.obj_greedy ? format_double(gap_pct(*s.obj_greedy, *s.ref)) : "");
    }
    table_.add_row(row);
  }
}

std::string format_summary(const std::vector<SummaryRow>& rows) {
  std::vector<std::string> header{"dataset", "instances", "aug", "obj", "ref_obj", "gap%", "no-aug gap%", "ref",
                                  "refused", "gap% accepted", "time", "inst/s"};
  const bool improved = any_improved(rows);
  if (improved) header.insert(header.end(), {"improved obj", "improved gap%"});
  const bool searched = any_searched(rows);
  if (searched) header.insert(header.end(), {"search", "greedy gap%", "s/inst"});
  std::vector<std::vector<std::string>> cells{header};
  for (const auto& r : rows) {
    const auto& g = r.gaps;
    const double rate = r.seconds > 0 ? static_cast<double>(g.instances) / r.seconds : 0.0;
    std::string ref = r.ref_name.empty() ? "-" : r.ref_name;
    if (g.reference_missing > 0 && g.with_reference > 0) ref += " (" + std::to_string(g.reference_missing) + " missing)";
    cells.push_back({r.dataset, std::to_string(g.instances), "x" + std::to_string(r.augment), fixed(g.obj, 4),
                     g.ref_obj ? fixed(*g.ref_obj, 4) : "-", g.gap_pct ? fixed(*g.gap_pct, 3) + "%" : "-",
                     g.gap_noaug_pct ? fixed(*g.gap_noaug_pct, 3) + "%" : "-", ref,
                     g.references_checked ? std::to_string(g.reference_refused) : "-",
                     g.gap_accepted_pct ? fixed(*g.gap_accepted_pct, 3) + "%" : "-", fixed(r.seconds, 1) + "s",
                     significant(rate, 3)});
    if (improved) {
      cells.back().push_back(g.obj_improved ? fixed(*g.obj_improved, 4) : "-");
      cells.back().push_back(g.gap_improved_pct ? fixed(*g.gap_improved_pct, 3) + "%" : "-");
    }
    if (searched) {
      cells.back().push_back(r.search.empty() ? "none" : r.search);
      cells.back().push_back(g.gap_greedy_pct ? fixed(*g.gap_greedy_pct, 3) + "%" : "-");
      cells.back().push_back(significant(g.instances > 0 ? r.seconds / static_cast<double>(g.instances) : 0.0, 3));
    }
  }
  std::vector<std::size_t> width(header.size(), 0);
  for (const auto& row : cells) {
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  }
  std::string out;
  for (const auto& row : cells) {
    std::string line;
    for (std::size_t c = 0; c < row.size(); ++c) {
      const std::string pad(width[c] - row[c].size(), ' ');
      line += c == 0 ? row[c] + pad : "  " + pad + row[c];  // names left, numbers right
    }
    out += line + "\n";
  }
  return out;
}

}  // namespace nco::train
