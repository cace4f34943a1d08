// Flat JSON objects, one per line (JSON Lines): what benchmarks print and read back. Values are
// strings, numbers or booleans; nesting is not needed and is refused when reading.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace nco {

using JsonValue = std::variant<std::string, double, bool>;

/// Keys in insertion order, so the printed line reads in the order it was built.
class JsonLine {
 public:
  JsonLine& add(const std::string& key, const std::string& value);
  JsonLine& add(const std::string& key, const char* value) { return add(key, std::string(value)); }
  JsonLine& add(const std::string& key, double value);
  JsonLine& add(const std::string& key, int64_t value) { return add(key, static_cast<double>(value)); }
  JsonLine& add(const std::string& key, int value) { return add(key, static_cast<double>(value)); }
  JsonLine& add(const std::string& key, bool value);
  /// `{"key": value, ...}` without a newline. Non-finite numbers are written as null.
  std::string str() const;

 private:
  std::vector<std::pair<std::string, JsonValue>> fields_;
};

using JsonObject = std::map<std::string, JsonValue>;

/// Parses one flat object. Throws DataError naming `origin` (e.g. "FILE:LINE") and the column
/// where the text stops being one.
JsonObject parse_json_line(const std::string& text, const std::string& origin);

/// The number under `key`, or `fallback` if it is absent or not a number (null included).
double json_number(const JsonObject& object, const std::string& key, double fallback);
/// The string under `key`, or "" if absent or not a string.
std::string json_string(const JsonObject& object, const std::string& key);

}  // namespace nco
