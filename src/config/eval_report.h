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
  int64_t size = 0, augment = 8;
  GapSummary gaps;
  double seconds = 0.0;
};

/// backbone,strategy,checkpoint,dataset,variant,size,instances,augment,obj,ref_obj,gap_pct,ref_name,time_s,
/// instances_per_s, then obj_noaug,gap_noaug_pct,ref_missing,ref_refused,gap_accepted_pct (how many
/// reference tours the env's rules refuse, and the gap over the instances whose reference they
/// accept; empty where the references carry no tours), and where any row was improved by the
/// classical solver obj_improved,gap_improved_pct. Means without a reference are empty fields.
CsvTable summary_table(const std::vector<SummaryRow>& rows);

/// dataset,index,obj,ref_obj,gap_pct,obj_noaug,gap_noaug_pct (empty ref/gap where the reference is missing),
/// ref_refused (1 where the env refuses the reference tour, empty where there is none to replay),
/// with `improved` also obj_improved,gap_improved_pct.
class PerInstanceTable {
 public:
  explicit PerInstanceTable(bool improved = false);
  void add(const std::string& dataset, const std::vector<InstanceScore>& scores);
  void write(const std::string& path) const { table_.write(path); }

 private:
  bool improved_;
  CsvTable table_;
};

/// Fixed-width text table of the summary (what a person reads on the terminal).
std::string format_summary(const std::vector<SummaryRow>& rows);

}  // namespace nco::train
