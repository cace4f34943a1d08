// The outputs of nco-eval: the summary CSV (one row per dataset), the per-instance CSV and the
// table printed on stdout.
#pragma once

#include <string>
#include <vector>

#include "core/csv.h"
#include "config/gaps.h"

namespace nco::train {

/// What identifies one dataset's evaluation in the summary.
struct SummaryRow {
  std::string backbone, strategy, checkpoint, dataset, variant, ref_name;
  std::string search, search_budget;  ///< eval.search's method and budget; empty: none
  int64_t size = 0, augment = 8;
  GapSummary gaps;
  double seconds = 0.0;
};

/// backbone,strategy,checkpoint,dataset,variant,size,instances,augment,obj,ref_obj,gap_pct,ref_name,time_s,
/// instances_per_s, then obj_noaug,gap_noaug_pct,ref_missing,ref_refused,gap_accepted_pct (how many
/// reference tours the env's rules refuse, and the gap over the instances whose reference they
/// accept; empty where the references carry no tours), and where any row was improved by the
/// classical solver obj_improved,gap_improved_pct, and where any row was searched (eval.search)
/// search,search_budget,s_per_instance,obj_greedy,gap_greedy_pct (the plain greedy decoding beside
/// the searched tours of obj and gap_pct). Means without a reference are empty fields.
CsvTable summary_table(const std::vector<SummaryRow>& rows);

/// dataset,index,obj,ref_obj,gap_pct,obj_noaug,gap_noaug_pct (empty ref/gap where the reference is missing),
/// ref_refused (1 where the env refuses the reference tour, empty where there is none to replay),
/// with `improved` also obj_improved,gap_improved_pct, with `searched` also obj_greedy,gap_greedy_pct.
class PerInstanceTable {
 public:
  explicit PerInstanceTable(bool improved = false, bool searched = false);
  void add(const std::string& dataset, const std::vector<InstanceScore>& scores);
  void write(const std::string& path) const { table_.write(path); }

 private:
  bool improved_, searched_;
  CsvTable table_;
};

/// Fixed-width text table of the summary (what a person reads on the terminal).
std::string format_summary(const std::vector<SummaryRow>& rows);

}  // namespace nco::train
