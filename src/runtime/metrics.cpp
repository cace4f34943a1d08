#include "runtime/metrics.h"

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"

namespace nco::train {

MetricsLog::MetricsLog(std::string path, std::vector<std::string> header) : path_(std::move(path)), header_(std::move(header)) {}

void MetricsLog::add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }

void MetricsLog::flush() const {
  CsvTable table(header_);
  for (const auto& r : rows_) table.add_row(r);
  table.write(path_);
}

void MetricsLog::restore(std::size_t keep) {
  rows_.clear();
  if (keep == 0 && !file_exists(path_)) return;
  const auto lines = split(read_file(path_), '\n');
  if (lines.empty() || lines[0] != join(header_, ",")) throw DataError(path_ + ": not this run's metrics file (header differs)");
  if (lines.size() < keep + 1) {
    throw DataError(path_ + ": has " + std::to_string(lines.size() - 1) + " rows, the checkpoint saw " + std::to_string(keep));
  }
  // Fields are plain numbers and names here: no quoting to undo.
  for (std::size_t i = 1; i <= keep; ++i) rows_.push_back(split(lines[i], ','));
}

}  // namespace nco::train
