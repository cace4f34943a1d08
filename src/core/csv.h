// A CSV table built in memory and written atomically. Fields are quoted only when needed.
#pragma once

#include <string>
#include <vector>

namespace nco {

class CsvTable {
 public:
  explicit CsvTable(std::vector<std::string> header);

  /// Appends a row; throws Error if it does not have one field per header column.
  void add_row(std::vector<std::string> fields);

  std::size_t rows() const { return rows_.size(); }
  std::string to_string() const;

  /// Atomic write (temp + rename), so an interrupted run never leaves a truncated CSV.
  void write(const std::string& path) const;

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

/// RFC 4180 quoting of one field.
std::string csv_field(const std::string& field);

}  // namespace nco
