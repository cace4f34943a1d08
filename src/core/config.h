// The YAML configuration engine: a schema of known keys with types, defaults and help; files
// that may `extends:` base files; dotted `key=value` overrides from the command line. Every
// value is validated against the schema, so a typo is an error that names the file and line,
// the key path and the nearest valid key, never a silently ignored setting.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace nco {

enum class ValueType { Bool, Int, Float, String, StringList, IntList, FloatList };

/// One leaf key of a schema.
struct KeySpec {
  std::string path;                  ///< dotted path, e.g. "train.batch_size"
  ValueType type = ValueType::String;
  std::string default_yaml;          ///< default as YAML text ("~" = null)
  std::string help;
  std::vector<std::string> choices;  ///< allowed values for String / StringList; empty = any
  bool nullable = false;             ///< whether null ("~") is a valid value
  /// The default before it last changed (YAML text; empty: never changed). A record written
  /// before the change (a sweep point's fingerprint) that leaves the key out meant this value,
  /// so fingerprints keep naming the key whenever its value differs from this one.
  std::string earlier_default;
};

class ConfigSchema {
 public:
  /// Adds a key; sections ("train") are implied by the paths. Throws std::logic_error on a
  /// duplicate or on a default that does not satisfy the key's own type.
  ConfigSchema& add(KeySpec spec);

  const KeySpec* find(const std::string& path) const;
  bool is_section(const std::string& path) const;
  const std::vector<KeySpec>& keys() const { return keys_; }
  std::vector<std::string> paths() const;

 private:
  std::vector<KeySpec> keys_;
  std::map<std::string, std::size_t> index_;
};

/// Human name of a type, for error messages ("an integer", "a list of strings", ...).
std::string describe(ValueType type);

/// Short name of a type for listings ("int", "list of strings", ...).
std::string type_name(ValueType type);

/// Every key of `schema`, one block per key in schema order: the path, its type, its default (and
/// choices, and whether null is allowed), then its help indented on the next line. What an app's
/// --list-keys prints.
std::string list_keys(const ConfigSchema& schema);

/// Parses a YAML file; a missing file or a syntax error is a ConfigError naming the file (and
/// line). `what` names the kind of file in the message ("config file", "sweep file").
YAML::Node load_yaml_file(const std::string& file, const std::string& what);

/// `name` as written inside `base_file`: absolute as is, otherwise relative to that file's folder.
std::string resolve_relative(const std::string& base_file, const std::string& name);

class Config {
 public:
  /// All keys at their defaults.
  explicit Config(const ConfigSchema& schema);

  /// Loads `files` in order (later files override earlier ones; each may name base files
  /// under `extends:`, resolved relative to itself), then applies `overrides` ("a.b=value",
  /// value parsed as YAML). Throws ConfigError naming the file/line or override at fault.
  static Config load(const ConfigSchema& schema, const std::vector<std::string>& files,
                     const std::vector<std::string>& overrides = {});

  /// Applies one "a.b=value" override after loading.
  void apply_override(const std::string& assignment);
  /// Sets one key from YAML text, validated like an override; `origin` names the source in errors.
  void set(const std::string& path, const std::string& yaml_value, const std::string& origin);

  bool get_bool(const std::string& path) const;
  int64_t get_int(const std::string& path) const;
  double get_float(const std::string& path) const;
  std::string get_string(const std::string& path) const;
  std::vector<std::string> get_strings(const std::string& path) const;
  std::vector<int64_t> get_ints(const std::string& path) const;
  /// get_int, and a ConfigError naming the key and its origin if the value is below `min`.
  int64_t get_int_at_least(const std::string& path, int64_t min) const;
  bool is_null(const std::string& path) const;

  /// The current value of `path` as flow-style YAML text ("pre", "[CVRP, VRPTW]", "~").
  std::string text(const std::string& path) const;

  /// Where the current value of `path` came from: "file.yaml:12", "command line" or "default".
  std::string origin(const std::string& path) const;

  /// The fully resolved configuration (every key, defaults included) as YAML, in schema order.
  std::string dump() const;

  /// Keys whose values differ from `other`'s (same schema), with both values: "key: a -> b".
  std::vector<std::string> differences(const Config& other) const;

  /// A configuration from YAML text (e.g. a run's stored config.resolved.yaml); `origin` names it.
  /// A key the text leaves out takes its earlier default where its default changed (the record
  /// was written before the change, so it ran at that value), else its default.
  static Config from_yaml(const ConfigSchema& schema, const std::string& text, const std::string& origin);
  /// What a record that leaves keys out meant: every key at its default, or at its earlier
  /// default where the default changed. from_yaml starts from it, and sweep fingerprints list
  /// the keys away from it.
  static Config baseline(const ConfigSchema& schema);

  const ConfigSchema& schema() const { return *schema_; }

 private:
  const KeySpec& spec(const std::string& path) const;
  void merge_tree(const YAML::Node& node, const std::string& prefix, const std::string& file);
  void assign(const KeySpec& spec, const YAML::Node& value, const std::string& origin);

  const ConfigSchema* schema_;
  std::map<std::string, YAML::Node> values_;   // path -> validated, normalised value
  std::map<std::string, std::string> origins_;
};

}  // namespace nco
