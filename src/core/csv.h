// A CSV table built in memory and written atomically, or read back from a file. Fields are
// quoted only when needed (RFC 4180).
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
  const std::vector<std::string>& header() const { return header_; }
  const std::vector<std::string>& row(std::size_t i) const { return rows_.at(i); }
  /// Index of the column named `name`; throws DataError naming the table's origin if absent.
  std::size_t column(const std::string& name) const;
  bool has_column(const std::string& name) const;
  std::string to_string() const;

  /// Atomic write (temp + rename), so an interrupted run never leaves a truncated CSV.
  void write(const std::string& path) const;

 private:
  friend CsvTable parse_csv(const std::string& text, const std::string& origin);
  std::vector<std::string> header_;
  std::string origin_;  ///< where a parsed table came from, for error messages
  std::vector<std::vector<std::string>> rows_;
};

/// Parses CSV text (the first record is the header). Throws DataError naming `origin` and the
/// line of a malformed record (unterminated quote, wrong field count).
CsvTable parse_csv(const std::string& text, const std::string& origin);
/// parse_csv of a file's contents; the error names the file.
CsvTable read_csv(const std::string& path);

/// RFC 4180 quoting of one field.
std::string csv_field(const std::string& field);

}  // namespace nco
