// A CSV log kept in memory and rewritten atomically on every flush, so a crash never leaves a
// truncated file and a resume can cut it back to the rows its checkpoint has seen.
#pragma once

#include <string>
#include <vector>

#include "core/csv.h"

namespace nco::train {

class MetricsLog {
 public:
  MetricsLog(std::string path, std::vector<std::string> header);

  void add(std::vector<std::string> row);
  std::size_t rows() const { return rows_.size(); }
  void flush() const;

  /// Reloads the first `keep` rows of an existing file (a resume). Throws DataError if the file
  /// has fewer or another header.
  void restore(std::size_t keep);

 private:
  std::string path_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace nco::train
