#include "core/config.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <set>
#include <stdexcept>

#include "core/error.h"
#include "core/strings.h"

namespace nco {

// ------------------------------------------------------------------------------ schema

namespace {

std::string parent_of(const std::string& path) {
  const auto dot = path.rfind('.');
  return dot == std::string::npos ? std::string() : path.substr(0, dot);
}

std::string leaf_of(const std::string& path) {
  const auto dot = path.rfind('.');
  return dot == std::string::npos ? path : path.substr(dot + 1);
}

std::string join_path(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

std::string scalar_text(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a mapping";
  return "null";
}

std::string mark_of(const YAML::Node& node, const std::string& file) {
  const auto mark = node.Mark();
  if (mark.line < 0) return file;
  return file + ":" + std::to_string(mark.line + 1);
}

bool is_null_node(const YAML::Node& n) {
  return !n.IsDefined() || n.IsNull() || (n.IsScalar() && (n.Scalar() == "~" || n.Scalar() == "null"));
}

std::optional<double> yaml_double(const YAML::Node& n) {
  if (!n.IsScalar()) return std::nullopt;
  const std::string s = to_lower(n.Scalar());
  if (s == ".inf" || s == "+.inf" || s == "inf") return INFINITY;
  if (s == "-.inf" || s == "-inf") return -INFINITY;
  if (s == ".nan" || s == "nan") return NAN;
  return parse_double(n.Scalar());
}

std::optional<bool> yaml_bool(const YAML::Node& n) {
  if (!n.IsScalar()) return std::nullopt;
  const std::string s = to_lower(n.Scalar());
  if (s == "true" || s == "yes" || s == "on") return true;
  if (s == "false" || s == "no" || s == "off") return false;
  return std::nullopt;
}

// Converts `value` to the canonical node of `spec`, or returns an explanation of what is wrong.
std::optional<std::string> normalise(const KeySpec& spec, const YAML::Node& value, YAML::Node& out) {
  if (is_null_node(value)) {
    if (!spec.nullable) return "expected " + describe(spec.type) + ", got null";
    out = YAML::Node(YAML::NodeType::Null);
    return std::nullopt;
  }
  auto scalar = [&](const YAML::Node& item, ValueType type, YAML::Node& dst) -> std::optional<std::string> {
    const std::string expected = "expected " + describe(spec.type) + ", got " + scalar_text(item);
    switch (type) {
      case ValueType::Bool: {
        const auto b = yaml_bool(item);
        if (!b) return expected;
        dst = YAML::Node(*b);
        return std::nullopt;
      }
      case ValueType::Int: {
        const auto i = item.IsScalar() ? parse_int(item.Scalar()) : std::nullopt;
        if (!i) return expected;
        dst = YAML::Node(*i);
        return std::nullopt;
      }
      case ValueType::Float: {
        const auto d = yaml_double(item);
        if (!d) return expected;
        dst = YAML::Node(*d);
        return std::nullopt;
      }
      default: {
        if (!item.IsScalar()) return expected;
        const std::string& s = item.Scalar();
        if (!spec.choices.empty() &&
            std::find(spec.choices.begin(), spec.choices.end(), s) == spec.choices.end()) {
          return "'" + s + "' is not one of {" + join(spec.choices, ", ") + "}" + did_you_mean(s, spec.choices);
        }
        dst = YAML::Node(s);
        return std::nullopt;
      }
    }
  };
  const bool is_list = spec.type == ValueType::StringList || spec.type == ValueType::IntList ||
                       spec.type == ValueType::FloatList;
  if (!is_list) return scalar(value, spec.type, out);

  const ValueType element = spec.type == ValueType::StringList ? ValueType::String
                            : spec.type == ValueType::IntList  ? ValueType::Int
                                                               : ValueType::Float;
  out = YAML::Node(YAML::NodeType::Sequence);
  if (value.IsMap()) return "expected " + describe(spec.type) + ", got a mapping";
  // A single scalar is accepted as a one-element list (`env.variants=CVRP`).
  std::vector<YAML::Node> items;
  if (value.IsSequence()) {
    for (const auto& item : value) items.push_back(item);
  } else {
    items.push_back(value);
  }
  for (std::size_t i = 0; i < items.size(); ++i) {
    YAML::Node converted;
    if (auto err = scalar(items[i], element, converted)) return "element " + std::to_string(i) + ": " + *err;
    out.push_back(converted);
  }
  return std::nullopt;
}

}  // namespace

std::string type_name(ValueType type) {
  switch (type) {
    case ValueType::Bool: return "bool";
    case ValueType::Int: return "int";
    case ValueType::Float: return "float";
    case ValueType::String: return "string";
    case ValueType::StringList: return "list of strings";
    case ValueType::IntList: return "list of ints";
    case ValueType::FloatList: return "list of floats";
  }
  return "value";
}

std::string list_keys(const ConfigSchema& schema) {
  std::string out;
  for (const auto& k : schema.keys()) {
    out += k.path + "  (" + type_name(k.type) + (k.nullable ? ", or null" : "") + ")  default: " + k.default_yaml;
    if (!k.choices.empty()) out += "  choices: " + join(k.choices, ", ");
    if (!k.earlier_default.empty()) out += "  (default until it changed: " + k.earlier_default + ")";
    out += "\n    " + (k.help.empty() ? std::string("(no help)") : k.help) + "\n";
  }
  return out;
}

std::string describe(ValueType type) {
  switch (type) {
    case ValueType::Bool: return "a boolean (true/false)";
    case ValueType::Int: return "an integer";
    case ValueType::Float: return "a number";
    case ValueType::String: return "a string";
    case ValueType::StringList: return "a list of strings";
    case ValueType::IntList: return "a list of integers";
    case ValueType::FloatList: return "a list of numbers";
  }
  return "a value";
}

ConfigSchema& ConfigSchema::add(KeySpec spec) {
  if (index_.count(spec.path)) throw std::logic_error("config schema: duplicate key " + spec.path);
  YAML::Node converted;
  if (auto err = normalise(spec, YAML::Load(spec.default_yaml), converted)) {
    throw std::logic_error("config schema: default of " + spec.path + ": " + *err);
  }
  if (!spec.earlier_default.empty()) {
    if (auto err = normalise(spec, YAML::Load(spec.earlier_default), converted)) {
      throw std::logic_error("config schema: earlier default of " + spec.path + ": " + *err);
    }
  }
  index_[spec.path] = keys_.size();
  keys_.push_back(std::move(spec));
  return *this;
}

const KeySpec* ConfigSchema::find(const std::string& path) const {
  const auto it = index_.find(path);
  return it == index_.end() ? nullptr : &keys_[it->second];
}

bool ConfigSchema::is_section(const std::string& path) const {
  const std::string prefix = path + ".";
  for (const auto& k : keys_) {
    if (starts_with(k.path, prefix)) return true;
  }
  return false;
}

std::vector<std::string> ConfigSchema::paths() const {
  std::vector<std::string> out;
  for (const auto& k : keys_) out.push_back(k.path);
  return out;
}

// ------------------------------------------------------------------------------ config

Config::Config(const ConfigSchema& schema) : schema_(&schema) {
  for (const auto& k : schema.keys()) {
    YAML::Node v;
    normalise(k, YAML::Load(k.default_yaml), v);
    values_[k.path] = v;
    origins_[k.path] = "default";
  }
}

namespace {

// Nearest valid key for an unknown `path`: first among the keys of the same section (a typo in
// the leaf), then among every key (a key in the wrong section).
std::string suggestion(const ConfigSchema& schema, const std::string& path) {
  std::vector<std::string> siblings;
  for (const auto& k : schema.keys()) {
    if (parent_of(k.path) == parent_of(path)) siblings.push_back(k.path);
  }
  if (auto n = nearest(path, siblings)) return " (did you mean '" + *n + "'?)";
  // Same leaf name in another section?
  for (const auto& k : schema.keys()) {
    if (leaf_of(k.path) == leaf_of(path)) return " (did you mean '" + k.path + "'?)";
  }
  return did_you_mean(path, schema.paths());
}

struct FileStack {
  std::vector<std::string> files;
  bool contains(const std::string& f) const { return std::find(files.begin(), files.end(), f) != files.end(); }
};

}  // namespace

std::string resolve_relative(const std::string& base_file, const std::string& name) {
  if (!name.empty() && name.front() == '/') return name;
  const auto slash = base_file.find_last_of('/');
  return slash == std::string::npos ? name : base_file.substr(0, slash + 1) + name;
}

YAML::Node load_yaml_file(const std::string& file, const std::string& what) {
  try {
    return YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw ConfigError(file + ": cannot open " + what);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(file + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
}

void Config::assign(const KeySpec& spec, const YAML::Node& value, const std::string& origin) {
  YAML::Node converted;
  if (auto err = normalise(spec, value, converted)) {
    throw ConfigError(origin + ": key '" + spec.path + "': " + *err);
  }
  // YAML::Node is a handle: assigning to a stored node would write through to every Config copy
  // sharing it. Rebind the handle instead, so copies stay independent.
  values_[spec.path].reset(converted);
  origins_[spec.path] = origin;
}

void Config::merge_tree(const YAML::Node& node, const std::string& prefix, const std::string& file) {
  for (const auto& entry : node) {
    if (!entry.first.IsScalar()) throw ConfigError(mark_of(entry.first, file) + ": keys must be plain names");
    const std::string key = entry.first.Scalar();
    const std::string path = join_path(prefix, key);
    if (prefix.empty() && key == "extends") continue;  // handled by load_file
    if (const KeySpec* spec = schema_->find(path)) {
      assign(*spec, entry.second, mark_of(entry.second, file));
    } else if (schema_->is_section(path)) {
      if (is_null_node(entry.second)) continue;  // an empty section is harmless
      if (!entry.second.IsMap()) {
        throw ConfigError(mark_of(entry.second, file) + ": '" + path + "' is a section and needs a mapping of keys, got " +
                          scalar_text(entry.second));
      }
      merge_tree(entry.second, path, file);
    } else {
      throw ConfigError(mark_of(entry.first, file) + ": unknown key '" + path + "'" + suggestion(*schema_, path));
    }
  }
}

namespace {

void load_file(Config& config, const std::string& file, FileStack& stack,
               const std::function<void(const YAML::Node&, const std::string&)>& merge) {
  if (stack.contains(file)) throw ConfigError(file + ": 'extends' cycle: " + join(stack.files, " -> ") + " -> " + file);
  const YAML::Node root = load_yaml_file(file, "config file");
  if (is_null_node(root)) return;  // empty file
  if (!root.IsMap()) throw ConfigError(file + ": a config file must be a mapping of keys");
  stack.files.push_back(file);
  if (const auto base = root["extends"]) {
    std::vector<std::string> bases;
    if (base.IsScalar()) {
      bases.push_back(base.Scalar());
    } else if (base.IsSequence()) {
      for (const auto& b : base) {
        if (!b.IsScalar()) throw ConfigError(mark_of(b, file) + ": 'extends' entries must be file names");
        bases.push_back(b.Scalar());
      }
    } else {
      throw ConfigError(mark_of(base, file) + ": 'extends' must be a file name or a list of file names");
    }
    for (const auto& b : bases) load_file(config, resolve_relative(file, b), stack, merge);
  }
  merge(root, file);
  stack.files.pop_back();
}

}  // namespace

Config Config::load(const ConfigSchema& schema, const std::vector<std::string>& files,
                    const std::vector<std::string>& overrides) {
  Config config(schema);
  for (const auto& f : files) {
    FileStack stack;
    load_file(config, f, stack, [&config](const YAML::Node& root, const std::string& file) {
      config.merge_tree(root, "", file);
    });
  }
  for (const auto& o : overrides) config.apply_override(o);
  return config;
}

void Config::apply_override(const std::string& assignment) {
  const auto eq = assignment.find('=');
  const std::string origin = "command-line override '" + assignment + "'";
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError(origin + ": expected key=value (for example train.batch_size=64)");
  }
  set(std::string(trim(assignment.substr(0, eq))), assignment.substr(eq + 1), origin);
}

void Config::set(const std::string& path, const std::string& yaml_value, const std::string& origin) {
  const KeySpec* spec = schema_->find(path);
  if (!spec) {
    if (schema_->is_section(path)) throw ConfigError(origin + ": '" + path + "' is a section; set one of its keys");
    throw ConfigError(origin + ": unknown key '" + path + "'" + suggestion(*schema_, path));
  }
  YAML::Node value;
  try {
    value = yaml_value.empty() ? YAML::Node(YAML::NodeType::Null) : YAML::Load(yaml_value);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(origin + ": value is not valid YAML: " + e.msg);
  }
  assign(*spec, value, origin);
}

const KeySpec& Config::spec(const std::string& path) const {
  const KeySpec* s = schema_->find(path);
  if (!s) throw std::logic_error("config: no such key in the schema: " + path);
  return *s;
}

namespace {
void require_type(const KeySpec& spec, ValueType t) {
  if (spec.type != t) throw std::logic_error("config: key " + spec.path + " read with the wrong type");
}
}  // namespace

bool Config::is_null(const std::string& path) const {
  spec(path);
  return values_.at(path).IsNull();
}

#define NCO_CONFIG_SCALAR_GETTER(name, ctype, vtype)                                          \
  ctype Config::name(const std::string& path) const {                                       \
    require_type(spec(path), vtype);                                                        \
    const YAML::Node& v = values_.at(path);                                                 \
    if (v.IsNull()) throw std::logic_error("config: key " + path + " is null; check is_null first"); \
    return v.as<ctype>();                                                                   \
  }
NCO_CONFIG_SCALAR_GETTER(get_bool, bool, ValueType::Bool)
NCO_CONFIG_SCALAR_GETTER(get_int, int64_t, ValueType::Int)
NCO_CONFIG_SCALAR_GETTER(get_float, double, ValueType::Float)
NCO_CONFIG_SCALAR_GETTER(get_string, std::string, ValueType::String)
#undef NCO_CONFIG_SCALAR_GETTER

#define NCO_CONFIG_LIST_GETTER(name, ctype, vtype)                 \
  std::vector<ctype> Config::name(const std::string& path) const { \
    require_type(spec(path), vtype);                               \
    std::vector<ctype> out;                                        \
    for (const auto& item : values_.at(path)) out.push_back(item.as<ctype>()); \
    return out;                                                    \
  }
NCO_CONFIG_LIST_GETTER(get_strings, std::string, ValueType::StringList)
NCO_CONFIG_LIST_GETTER(get_ints, int64_t, ValueType::IntList)

int64_t Config::get_int_at_least(const std::string& path, int64_t min) const {
  const int64_t v = get_int(path);
  if (v < min) throw ConfigError(origin(path) + ": key '" + path + "': must be at least " + std::to_string(min));
  return v;
}
#undef NCO_CONFIG_LIST_GETTER

std::string Config::origin(const std::string& path) const {
  spec(path);
  return origins_.at(path);
}

namespace {
std::string flow_text(const YAML::Node& n) {
  YAML::Emitter e;
  e << YAML::Flow << n;
  return std::string(e.c_str());
}
}  // namespace

std::string Config::text(const std::string& path) const {
  spec(path);
  return flow_text(values_.at(path));
}

std::vector<std::string> Config::differences(const Config& other) const {
  std::vector<std::string> out;
  for (const auto& k : schema_->keys()) {
    const std::string a = flow_text(values_.at(k.path)), b = flow_text(other.values_.at(k.path));
    if (a != b) out.push_back(k.path + ": " + a + " -> " + b);
  }
  return out;
}

Config Config::baseline(const ConfigSchema& schema) {
  Config config(schema);
  for (const auto& k : schema.keys()) {
    if (!k.earlier_default.empty()) config.set(k.path, k.earlier_default, "earlier default");
  }
  return config;
}

Config Config::from_yaml(const ConfigSchema& schema, const std::string& text, const std::string& origin) {
  // A stored record (a resolved config, a checkpoint's) written before a key's default changed
  // and without the key ran at the earlier default.
  Config config = baseline(schema);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(origin + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  if (is_null_node(root)) return config;
  if (!root.IsMap()) throw ConfigError(origin + ": a config must be a mapping of keys");
  config.merge_tree(root, "", origin);
  return config;
}

std::string Config::dump() const {
  // Rebuild the nested tree in schema order so the dump reads like a hand-written config.
  YAML::Emitter out;
  out << YAML::BeginMap;
  std::vector<std::string> open;  // currently open sections, outermost first
  for (const auto& k : schema_->keys()) {
    std::vector<std::string> parts = split(k.path, '.');
    std::vector<std::string> sections(parts.begin(), parts.end() - 1);
    std::size_t common = 0;
    while (common < open.size() && common < sections.size() && open[common] == sections[common]) ++common;
    while (open.size() > common) {
      out << YAML::EndMap;
      open.pop_back();
    }
    for (std::size_t i = common; i < sections.size(); ++i) {
      out << YAML::Key << sections[i] << YAML::Value << YAML::BeginMap;
      open.push_back(sections[i]);
    }
    out << YAML::Key << parts.back() << YAML::Value;
    const YAML::Node& v = values_.at(k.path);
    if (v.IsSequence()) {
      out << YAML::Flow << v;
    } else if (v.IsNull()) {
      out << YAML::Null;
    } else if (k.type == ValueType::Float) {
      const double d = v.as<double>();
      if (std::isinf(d)) out << (d > 0 ? ".inf" : "-.inf");
      else out << format_double(d);
    } else {
      out << v;
    }
  }
  while (!open.empty()) {
    out << YAML::EndMap;
    open.pop_back();
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace nco
