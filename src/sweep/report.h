// The report of a sweep, gathered from its point directories (so it can be rebuilt at any time,
// e.g. after a cluster ran the points):
//
//   results.csv     one row per point x dataset: point, status, every axis key, then nco-eval's
//                   summary columns (timings left out, so the file depends only on the results)
//   table.md        the paper's layout: one row per configuration (points that differ only in the
//                   replicate axis, e.g. the seed, form one row: mean ± std), the datasets as
//                   columns, seen ones first (marked *), then Avg seen / Avg unseen / Avg all, the
//                   best per column in bold, parameter counts and best-solution counts; and, with a
//                   baseline row, the paired comparison of every other row with it
//   table.csv       the same numbers at full precision
//   comparison.csv  the paired comparisons: mean per-instance gap difference with its stratified
//                   bootstrap 95% interval, and on how many datasets the row is better
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sweep/sweep_file.h"

namespace nco::sweep {

struct ReportOutcome {
  int64_t done = 0, failed = 0, pending = 0;  ///< points by state
  std::string markdown;                       ///< table.md's contents
  std::vector<std::string> files;             ///< what was written
};

/// Gathers the points' outputs and writes the report files into `sweep.dir` (atomically).
ReportOutcome write_report(const Sweep& sweep);

}  // namespace nco::sweep
