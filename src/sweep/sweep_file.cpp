#include "sweep/sweep_file.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>

#include <yaml-cpp/yaml.h>

#include "core/error.h"
#include "core/strings.h"
#include "problem/env_config.h"
#include "problem/variant.h"
#include "catalog/model_config.h"
#include "config/eval_config.h"
#include "config/run_config.h"
#include "config/suites.h"
#include "config/train_config.h"

namespace nco::sweep {

const ConfigSchema& point_schema() {
  static const ConfigSchema schema = [] {
    ConfigSchema s;
    s.add({"point.checkpoint", ValueType::String, "~",
           "eval-only sweeps: the model file a point evaluates (an nco model or checkpoint; with point.from=official "
           "an official checkpoint)", {}, true});
    s.add({"point.from", ValueType::String, "nco", "format of point.checkpoint", {"nco", "official"}});
    s.add({"point.backbone", ValueType::String, "~", "with point.from=official: the checkpoint's backbone",
           model::official_backbone_names(), true});
    s.add({"point.heads", ValueType::Int, "8", "with point.from=official: attention heads (the tensors do not tell)"});
    return s;
  }();
  return schema;
}

namespace {

const std::vector<std::string> kTopLevel{"name", "dir", "base", "set", "axes", "point_name", "stages", "report", "resources"};
// Keys that say how or where a point runs, not what it computes: thread counts, and where the
// published datasets lie (a results directory made with data.root=/some/path/data reports the same
// from any other checkout's path to the same files).
const std::vector<std::string> kExecutionKeys{"train.threads", "eval.threads", "data.root"};

std::string mark_of(const YAML::Node& node, const std::string& file) {
  const auto mark = node.Mark();
  return mark.line < 0 ? file : file + ":" + std::to_string(mark.line + 1);
}

std::string yaml_text(const YAML::Node& node) {
  YAML::Emitter e;
  e << YAML::Flow << node;
  return e.c_str();
}

// What a value looks like in a point name, a row label or a results.csv column.
std::string display_text(const std::string& yaml) {
  const YAML::Node n = YAML::Load(yaml);
  if (n.IsScalar()) return n.Scalar();
  if (n.IsSequence()) {
    std::vector<std::string> parts;
    for (const auto& item : n) parts.push_back(item.IsScalar() ? item.Scalar() : yaml_text(item));
    return join(parts, "+");
  }
  return yaml;
}

bool is_known_key(const std::string& path) {
  return run_config_schema().find(path) || point_schema().find(path);
}

std::string key_suggestion(const std::string& path) {
  std::vector<std::string> all = run_config_schema().paths();
  for (const auto& p : point_schema().paths()) all.push_back(p);
  return did_you_mean(path, all);
}

// One key=value the sweep applies to a point, with where it was written.
struct Setting {
  std::string key, yaml, origin;
};

// A `set:` mapping (a config-file body: nested sections or dotted keys) as flat settings.
void flatten(const YAML::Node& node, const std::string& prefix, const std::string& file, std::vector<Setting>& out) {
  if (!node.IsMap()) throw ConfigError(mark_of(node, file) + ": '" + (prefix.empty() ? "set" : prefix) + "' must be a mapping of keys");
  for (const auto& entry : node) {
    const std::string key = entry.first.Scalar();
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (is_known_key(path)) {
      out.push_back({path, yaml_text(entry.second), mark_of(entry.second, file)});
    } else if ((run_config_schema().is_section(path) || point_schema().is_section(path)) && entry.second.IsMap()) {
      flatten(entry.second, path, file, out);
    } else {
      throw ConfigError(mark_of(entry.first, file) + ": unknown key '" + path + "'" + key_suggestion(path));
    }
  }
}

void apply(Config& config, Config& point, const Setting& s) {
  if (starts_with(s.key, "point.")) point.set(s.key, s.yaml, s.origin);
  else config.set(s.key, s.yaml, s.origin);
}

void check_keys(const YAML::Node& map, const std::vector<std::string>& allowed, const std::string& section,
                const std::string& file) {
  for (const auto& entry : map) {
    const std::string key = entry.first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      throw ConfigError(mark_of(entry.first, file) + ": unknown key '" + (section.empty() ? key : section + "." + key) +
                        "'" + did_you_mean(key, allowed) + " (known: " + join(allowed, ", ") + ")");
    }
  }
}

std::vector<std::string> string_list(const YAML::Node& node, const std::string& what, const std::string& file) {
  std::vector<std::string> out;
  if (!node || node.IsNull()) return out;  // absent or empty
  if (node.IsScalar()) {
    out.push_back(node.Scalar());
  } else if (node.IsSequence()) {
    for (const auto& item : node) {
      if (!item.IsScalar()) throw ConfigError(mark_of(item, file) + ": " + what + " entries must be plain strings");
      out.push_back(item.Scalar());
    }
  } else {
    throw ConfigError(mark_of(node, file) + ": " + what + " must be a string or a list of strings");
  }
  return out;
}

std::string scalar(const YAML::Node& node, const std::string& what, const std::string& file) {
  if (!node.IsScalar()) throw ConfigError(mark_of(node, file) + ": " + what + " must be a plain value");
  return node.Scalar();
}

int64_t integer(const YAML::Node& node, const std::string& what, const std::string& file, int64_t min) {
  const auto v = parse_int(scalar(node, what, file));
  if (!v || *v < min) throw ConfigError(mark_of(node, file) + ": " + what + " must be an integer of at least " + std::to_string(min));
  return *v;
}

std::string file_stem(const std::string& path) {
  const std::string f = path.substr(path.find_last_of('/') + 1);
  return f.substr(0, f.find('.'));
}

Axis parse_axis_entry(const std::string& key, const YAML::Node& values, const std::string& origin, const std::string& file,
                      const YAML::Node& key_node) {
  if (!is_known_key(key)) throw ConfigError(mark_of(key_node, file) + ": axis: unknown key '" + key + "'" + key_suggestion(key));
  if (!values.IsSequence()) throw ConfigError(mark_of(values, file) + ": axis '" + key + "' needs a list of values");
  if (values.size() == 0) throw ConfigError(mark_of(values, file) + ": axis '" + key + "' has no values");
  Axis axis;
  axis.keys.push_back(key);
  axis.values.emplace_back();
  for (const auto& v : values) axis.values.back().push_back(yaml_text(v));
  axis.origin = origin;
  return axis;
}

std::vector<Axis> parse_axes(const YAML::Node& node, const std::string& file) {
  std::vector<Axis> axes;
  if (!node) return axes;
  if (!node.IsSequence()) {
    throw ConfigError(mark_of(node, file) + ": 'axes' must be a list, each entry 'key: [values]' or 'zip: {key: [values], ...}'");
  }
  for (const auto& entry : node) {
    if (!entry.IsMap() || entry.size() != 1) {
      throw ConfigError(mark_of(entry, file) + ": an axis is one 'key: [values]' or 'zip: {key: [values], ...}'");
    }
    const auto item = *entry.begin();
    const std::string key = item.first.Scalar();
    const std::string origin = mark_of(item.first, file);
    if (key != "zip") {
      axes.push_back(parse_axis_entry(key, item.second, origin, file, item.first));
      continue;
    }
    if (!item.second.IsMap() || item.second.size() < 1) {
      throw ConfigError(mark_of(item.second, file) + ": 'zip' needs a mapping of keys to equally long value lists");
    }
    Axis group;
    group.origin = origin;
    std::string first_key;
    for (const auto& member : item.second) {
      Axis one = parse_axis_entry(member.first.Scalar(), member.second, origin, file, member.first);
      if (!group.keys.empty() && one.size() != group.size()) {
        throw ConfigError(mark_of(member.first, file) + ": zip group: '" + one.keys[0] + "' has " + std::to_string(one.size()) +
                          " values, '" + first_key + "' has " + std::to_string(group.size()) + " (a zip group's lists must be equally long)");
      }
      if (group.keys.empty()) first_key = one.keys[0];
      group.keys.push_back(one.keys[0]);
      group.values.push_back(one.values[0]);
    }
    axes.push_back(group);
  }
  std::set<std::string> seen;
  for (const auto& a : axes) {
    for (const auto& k : a.keys) {
      if (!seen.insert(k).second) throw ConfigError(a.origin + ": key '" + k + "' is on two axes");
    }
  }
  return axes;
}

// Point names become directory names: keep them to characters every file system and shell takes.
std::string safe_name(const std::string& s) {
  std::string out;
  for (char c : s) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' || c == '+' || c == '=';
    out += ok ? c : '_';
  }
  return out;
}

// stages.analyze: {suite, data, reference, variant, num, index, gamma, masks, heatmaps}.
AnalyzeStage parse_analyze_stage(const YAML::Node& node, const std::string& file) {
  if (!node.IsMap()) throw ConfigError(mark_of(node, file) + ": 'stages.analyze' must be a mapping (suite, data, num, ...)");
  const std::vector<std::string> known{"suite", "data", "reference", "variant", "num", "index", "gamma", "masks", "heatmaps"};
  check_keys(node, known, "stages.analyze", file);
  AnalyzeStage a;
  a.enabled = true;
  const auto text = [&](const char* key) { return scalar(node[key], "'stages.analyze." + std::string(key) + "'", file); };
  const auto flag = [&](const char* key, bool& out) {
    if (!node[key]) return;
    const std::string v = to_lower(text(key));
    if (v != "true" && v != "false") throw ConfigError(mark_of(node[key], file) + ": 'stages.analyze." + key + "' must be true or false");
    out = v == "true";
  };
  const auto count = [&](const char* key, int64_t& out, int64_t least) {
    if (!node[key]) return;
    const auto v = parse_int(text(key));
    if (!v || *v < least) {
      throw ConfigError(mark_of(node[key], file) + ": 'stages.analyze." + key + "' must be an integer >= " + std::to_string(least));
    }
    out = *v;
  };
  if (node["suite"]) a.suite = text("suite");
  if (node["data"]) a.data = string_list(node["data"], "'stages.analyze.data'", file);
  if (node["reference"]) a.reference = string_list(node["reference"], "'stages.analyze.reference'", file);
  if (node["variant"]) a.variant = text("variant");
  count("num", a.num, 1);
  count("index", a.index, 0);
  if (node["gamma"]) {
    const auto g = parse_double(text("gamma"));
    if (!g || !(*g > 0)) throw ConfigError(mark_of(node["gamma"], file) + ": 'stages.analyze.gamma' must be a number > 0");
    a.gamma = *g;
  }
  flag("masks", a.masks);
  flag("heatmaps", a.heatmaps);
  if (a.suite.empty() && a.data.empty()) {
    throw ConfigError(mark_of(node, file) + ": 'stages.analyze' names no datasets (give suite or data)");
  }
  if (!a.reference.empty() && a.reference.size() != a.data.size()) {
    throw ConfigError(mark_of(node, file) + ": 'stages.analyze' has " + std::to_string(a.data.size()) + " data and " +
                      std::to_string(a.reference.size()) + " reference files (one reference per data file; 'none' for none)");
  }
  return a;
}

}  // namespace

std::string render_template(const std::string& pattern, const std::string& origin,
                            const std::function<std::optional<std::string>(const std::string&)>& lookup) {
  std::string out;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] == '}') throw ConfigError(origin + ": template '" + pattern + "': '}' without '{'");
    if (pattern[i] != '{') {
      out += pattern[i];
      continue;
    }
    const auto close = pattern.find('}', i);
    if (close == std::string::npos) throw ConfigError(origin + ": template '" + pattern + "': '{' without '}'");
    const std::string key = pattern.substr(i + 1, close - i - 1);
    const auto value = lookup(key);
    if (!value) throw ConfigError(origin + ": template '" + pattern + "': unknown key '{" + key + "}'" + key_suggestion(key));
    out += *value;
    i = close;
  }
  return out;
}

std::string AnalyzeStage::fingerprint_text() const {
  std::string text = "stages.analyze.suite: '" + suite + "'\n";
  text += "stages.analyze.data: [" + join(data, ", ") + "]\n";
  text += "stages.analyze.reference: [" + join(reference, ", ") + "]\n";
  text += "stages.analyze.variant: '" + variant + "'\n";
  text += "stages.analyze.num: " + std::to_string(num) + "\n";
  text += "stages.analyze.index: " + std::to_string(index) + "\n";
  text += "stages.analyze.gamma: " + format_double(gamma) + "\n";
  text += "stages.analyze.masks: " + std::string(masks ? "true" : "false") + "\n";
  text += "stages.analyze.heatmaps: " + std::string(heatmaps ? "true" : "false") + "\n";
  return text;
}

std::string SweepPoint::fingerprint_text(const EvalStage& eval, bool train) const {
  // One "key: value" line per setting, so a change can be reported key by key. Keys at their
  // schema default are left out: a later version that adds a key (at a default that keeps the
  // old behaviour) does not make every finished point stale. Where a key's default changed, the
  // earlier default is what a missing line meant, so the line is written whenever the value
  // differs from that one: a point at the old value keeps its fingerprint, one at the new
  // default does not pass for the old behaviour.
  std::string text = "stages.train: " + std::string(train ? "true" : "false") + "\n";
  text += "stages.eval: " + std::string(eval.enabled ? "true" : "false") + "\n";
  if (eval.enabled) {
    text += "stages.eval.data: [" + join(eval.data, ", ") + "]\n";
    text += "stages.eval.reference: [" + join(eval.reference, ", ") + "]\n";
    text += "stages.eval.variant: '" + eval.variant + "'\n";
    if (eval.seen_only) text += "stages.eval.seen_only: true\n";
  }
  for (const Config* c : {&point, &config}) {
    const Config baseline = Config::baseline(c->schema());
    for (const auto& k : c->schema().keys()) {
      if (std::find(kExecutionKeys.begin(), kExecutionKeys.end(), k.path) != kExecutionKeys.end()) continue;
      const std::string value = c->text(k.path);
      if (value != baseline.text(k.path)) text += k.path + ": " + value + "\n";
    }
  }
  return text;
}

std::vector<std::string> Sweep::rows() const {
  std::vector<std::string> out;
  for (const auto& p : points) {
    if (std::find(out.begin(), out.end(), p.row) == out.end()) out.push_back(p.row);
  }
  return out;
}

const SweepPoint& Sweep::find_point(const std::string& name_or_index) const {
  // A number is an index (what a job array passes), even where a point is named like one.
  if (const auto i = parse_int(name_or_index)) {
    if (*i >= 0 && *i < static_cast<int64_t>(points.size())) return points[static_cast<std::size_t>(*i)];
  } else {
    for (const auto& p : points) {
      if (p.name == name_or_index) return p;
    }
  }
  std::vector<std::string> names;
  for (const auto& p : points) names.push_back(p.name);
  throw ConfigError(file + ": no point '" + name_or_index + "' (points 0-" + std::to_string(points.size() - 1) + ": " +
                    join(names, ", ") + ")" + did_you_mean(name_or_index, names));
}

namespace {

// stages.eval: data and reference files, the variant, seen_only, and eval.* keys (which become
// settings of every point).
EvalStage parse_eval_stage(const YAML::Node& eval, const std::string& file, std::vector<Setting>& settings) {
  EvalStage stage;
  if (!eval.IsMap()) throw ConfigError(mark_of(eval, file) + ": 'stages.eval' must be a mapping (suite, data, reference, eval.* keys)");
  stage.enabled = true;
  for (const auto& entry : eval) {
    const std::string key = entry.first.Scalar();
    if (key == "data") stage.data = string_list(entry.second, "'stages.eval.data'", file);
    else if (key == "reference") stage.reference = string_list(entry.second, "'stages.eval.reference'", file);
    else if (key == "variant") stage.variant = scalar(entry.second, "'stages.eval.variant'", file);
    else if (key == "seen_only") {
      const std::string v = to_lower(scalar(entry.second, "'stages.eval.seen_only'", file));
      if (v != "true" && v != "false") throw ConfigError(mark_of(entry.second, file) + ": 'stages.eval.seen_only' must be true or false");
      stage.seen_only = v == "true";
    }
    else if (run_config_schema().find("eval." + key)) settings.push_back({"eval." + key, yaml_text(entry.second), mark_of(entry.second, file)});
    else {
      std::vector<std::string> known{"data", "reference", "variant", "seen_only"};
      for (const auto& p : run_config_schema().paths()) {
        if (starts_with(p, "eval.")) known.push_back(p.substr(5));
      }
      throw ConfigError(mark_of(entry.first, file) + ": unknown key 'stages.eval." + key + "'" + did_you_mean(key, known));
    }
  }
  if (!stage.reference.empty() && stage.reference.size() != stage.data.size()) {
    throw ConfigError(mark_of(eval, file) + ": 'stages.eval' has " + std::to_string(stage.data.size()) + " data and " +
                      std::to_string(stage.reference.size()) + " reference files (one reference per data file; 'none' for none)");
  }
  return stage;
}

// stages: train (bool), eval, analyze; at least one of train and eval.
void parse_stages(const YAML::Node& root, const std::string& file, Sweep& sw, std::vector<Setting>& settings) {
  if (const auto stages = root["stages"]) {
    if (!stages.IsMap()) throw ConfigError(mark_of(stages, file) + ": 'stages' must be a mapping {train: bool, eval: {...}}");
    check_keys(stages, {"train", "eval", "analyze"}, "stages", file);
    if (const auto analyze = stages["analyze"]; analyze && !analyze.IsNull()) sw.analyze = parse_analyze_stage(analyze, file);
    if (stages["train"]) {
      const std::string t = to_lower(scalar(stages["train"], "'stages.train'", file));
      if (t != "true" && t != "false") throw ConfigError(mark_of(stages["train"], file) + ": 'stages.train' must be true or false");
      sw.train = t == "true";
    }
    if (const auto eval = stages["eval"]; eval && !eval.IsNull()) sw.eval = parse_eval_stage(eval, file, settings);
  } else {
    throw ConfigError(file + ": no 'stages' (train and/or eval)");
  }
  if (!sw.train && !sw.eval.enabled) throw ConfigError(mark_of(root["stages"], file) + ": 'stages' runs nothing (set train: true or an eval stage)");
}

// report: row and replicate templates, baseline, seen variants, metric, bootstrap settings.
// Returns where the baseline was set (for the error if it names no row).
std::string parse_report(const YAML::Node& report, const std::string& file, const std::set<std::string>& axis_keys,
                         ReportSpec& spec) {
  std::string baseline_origin = file;
  if (!report.IsMap()) throw ConfigError(mark_of(report, file) + ": 'report' must be a mapping");
  check_keys(report, {"row", "replicate", "baseline", "seen", "metric", "bootstrap_resamples", "bootstrap_seed"}, "report", file);
  if (report["metric"]) {
    spec.metric = scalar(report["metric"], "'report.metric'", file);
    const auto& metrics = report_metrics();
    if (std::find(metrics.begin(), metrics.end(), spec.metric) == metrics.end()) {
      throw ConfigError(mark_of(report["metric"], file) + ": 'report.metric' is '" + spec.metric + "'; one of " +
                        join(metrics, ", ") + did_you_mean(spec.metric, metrics));
    }
  }
  if (report["row"]) spec.row_template = scalar(report["row"], "'report.row'", file);
  if (report["replicate"]) {
    spec.replicate_key = scalar(report["replicate"], "'report.replicate'", file);
    if (!axis_keys.count(spec.replicate_key)) {
      throw ConfigError(mark_of(report["replicate"], file) + ": 'report.replicate' is '" + spec.replicate_key +
                        "', which is not an axis of this sweep" +
                        did_you_mean(spec.replicate_key, std::vector<std::string>(axis_keys.begin(), axis_keys.end())));
    }
  }
  if (report["baseline"]) {
    spec.baseline = scalar(report["baseline"], "'report.baseline'", file);
    baseline_origin = mark_of(report["baseline"], file);
  }
  spec.seen = string_list(report["seen"], "'report.seen'", file);
  for (const auto& v : spec.seen) {
    try {
      (void)Variant::parse(v);
    } catch (const std::exception& e) {
      throw ConfigError(mark_of(report["seen"], file) + ": 'report.seen': " + e.what());
    }
  }
  if (report["bootstrap_resamples"]) spec.bootstrap_resamples = integer(report["bootstrap_resamples"], "'report.bootstrap_resamples'", file, 1);
  if (report["bootstrap_seed"]) spec.bootstrap_seed = integer(report["bootstrap_seed"], "'report.bootstrap_seed'", file, 0);
  return baseline_origin;
}

// resources, for --emit slurm.
Resources parse_resources(const YAML::Node& res, const std::string& file) {
  Resources out;
  if (!res.IsMap()) throw ConfigError(mark_of(res, file) + ": 'resources' must be a mapping");
  check_keys(res, {"cpus_per_task", "mem", "time", "partition", "max_parallel", "extra"}, "resources", file);
  if (res["cpus_per_task"]) out.cpus_per_task = integer(res["cpus_per_task"], "'resources.cpus_per_task'", file, 1);
  if (res["mem"]) out.mem = scalar(res["mem"], "'resources.mem'", file);
  if (res["time"]) out.time = scalar(res["time"], "'resources.time'", file);
  if (res["partition"] && !res["partition"].IsNull()) out.partition = scalar(res["partition"], "'resources.partition'", file);
  if (res["max_parallel"]) out.max_parallel = integer(res["max_parallel"], "'resources.max_parallel'", file, 0);
  out.extra = string_list(res["extra"], "'resources.extra'", file);
  return out;
}

// The point-name and row templates a sweep file leaves out: every axis value, joined; rows leave
// out the replicate axis (with the keys zipped to it, which move with it).
void default_templates(Sweep& sw) {
  std::vector<std::string> all_keys, row_keys;
  for (const auto& a : sw.axes) {
    const bool replicate = std::find(a.keys.begin(), a.keys.end(), sw.report.replicate_key) != a.keys.end();
    for (const auto& k : a.keys) {
      if (starts_with(k, "point.checkpoint")) continue;  // a path: other axis keys name the point better
      all_keys.push_back("{" + k + "}");
      if (!replicate) row_keys.push_back("{" + k + "}");
    }
  }
  if (sw.name_template.empty()) sw.name_template = all_keys.empty() ? sw.name : join(all_keys, "-");
  if (sw.report.row_template.empty()) sw.report.row_template = row_keys.empty() ? sw.name : join(row_keys, "-");
}

// Every section of a point's configuration, checked now, so that a bad value fails the sweep
// before any point runs.
void check_point(const Sweep& sw, const SweepPoint& p, const YAML::Node& stages, const std::string& file) {
  const EnvConfig env = read_env_config(p.config);
  (void)model::read_model_config(p.config, env.protocol, env.variants);
  if (sw.train) (void)train::read_train_config(p.config, env.protocol);
  const train::EvalConfig eval = train::read_eval_config(p.config);
  if (sw.eval.enabled && !eval.suite && sw.eval.data.empty()) {
    throw ConfigError(mark_of(stages, file) + ": the eval stage names no datasets (give stages.eval.suite or stages.eval.data)");
  }
  if (sw.analyze.enabled && !sw.analyze.suite.empty()) (void)train::suite_datasets(sw.analyze.suite, eval.data_root);
  const bool has_checkpoint = !p.point.is_null("point.checkpoint");
  if (sw.train && has_checkpoint) {
    throw ConfigError(p.point.origin("point.checkpoint") + ": point.checkpoint is for eval-only sweeps; this sweep trains (stages.train is true)");
  }
  if (!sw.train && !has_checkpoint) {
    throw ConfigError(file + ": point '" + p.name + "' has no model to evaluate: an eval-only sweep (stages.train: false) needs "
                      "point.checkpoint, in 'set' or on an axis");
  }
  if (p.point.get_string("point.from") == "official" && p.point.is_null("point.backbone")) {
    throw ConfigError(p.point.origin("point.from") + ": point.from=official needs point.backbone");
  }
}

// The cross product of the axes, the first axis slowest: one point per combination, with its
// name, row, replicate, directory and checked configuration.
void expand_points(Sweep& sw, const YAML::Node& stages, const std::string& file, const std::vector<Setting>& settings,
                   const std::set<std::string>& axis_keys) {
  const auto& overrides = sw.overrides;
  for (const auto& o : overrides) {
    const std::string key(trim(o.substr(0, o.find('='))));
    if (axis_keys.count(key)) {
      throw ConfigError("command-line override '" + o + "': '" + key + "' is an axis of " + file +
                        " (select points with --only instead)");
    }
  }
  Config base = Config::load(run_config_schema(), sw.base);
  Config base_point(point_schema());
  for (const auto& s : settings) apply(base, base_point, s);
  for (const auto& o : overrides) {
    const std::string key(trim(o.substr(0, o.find('='))));
    if (starts_with(key, "point.")) base_point.apply_override(o);
    else base.apply_override(o);
  }
  std::size_t total = 1;
  for (const auto& a : sw.axes) total *= a.size();
  std::map<std::string, int64_t> names;
  for (std::size_t index = 0; index < total; ++index) {
    SweepPoint p{static_cast<int64_t>(index), "", "", "", {}, "", base, base_point};
    std::size_t rest = index;
    std::vector<std::size_t> pick(sw.axes.size());
    for (std::size_t a = sw.axes.size(); a-- > 0;) {
      pick[a] = rest % sw.axes[a].size();
      rest /= sw.axes[a].size();
    }
    std::map<std::string, std::string> shown;
    for (std::size_t a = 0; a < sw.axes.size(); ++a) {
      const Axis& axis = sw.axes[a];
      for (std::size_t k = 0; k < axis.keys.size(); ++k) {
        const std::string& yaml = axis.values[k][pick[a]];
        apply(p.config, p.point, {axis.keys[k], yaml, axis.origin + " (axis '" + axis.keys[k] + "', value " + yaml + ")"});
        p.assignments.push_back({axis.keys[k], yaml, display_text(yaml)});
        shown[axis.keys[k]] = p.assignments.back().display;
      }
    }
    auto lookup = [&](const std::string& key) -> std::optional<std::string> {
      if (const auto it = shown.find(key); it != shown.end()) return it->second;
      if (run_config_schema().find(key)) return display_text(p.config.text(key));
      if (point_schema().find(key)) return display_text(p.point.text(key));
      return std::nullopt;
    };
    p.name = safe_name(render_template(sw.name_template, file + ": point_name", lookup));
    p.row = render_template(sw.report.row_template, file + ": report.row", lookup);
    if (!sw.report.replicate_key.empty()) p.replicate = shown[sw.report.replicate_key];
    if (const auto [it, fresh] = names.emplace(p.name, p.index); !fresh) {
      throw ConfigError(file + ": points " + std::to_string(it->second) + " and " + std::to_string(p.index) + " are both named '" +
                        p.name + "': the point_name template '" + sw.name_template + "' must tell every point apart (add the axis keys it lacks)");
    }
    p.dir = sw.dir + "/" + p.name;
    p.config.set("run.dir", p.dir, "nco-sweep (the point's directory)");
    if (p.config.get_string("run.name") == "run") p.config.set("run.name", p.name, "nco-sweep (the point's name)");

    check_point(sw, p, stages, file);
    sw.points.push_back(std::move(p));
  }
}

}  // namespace

Sweep load_sweep(const std::string& file, const std::vector<std::string>& overrides) {
  const YAML::Node root = load_yaml_file(file, "sweep file");
  if (!root.IsMap()) throw ConfigError(file + ": a sweep file must be a mapping of keys (name, base, set, axes, ...)");
  check_keys(root, kTopLevel, "", file);

  Sweep sw;
  sw.file = file;
  sw.name = root["name"] ? scalar(root["name"], "'name'", file) : file_stem(file);
  if (safe_name(sw.name) != sw.name) throw ConfigError(mark_of(root["name"], file) + ": 'name' may hold letters, digits and . _ - + = only");
  sw.dir = root["dir"] ? scalar(root["dir"], "'dir'", file) : "runs/sweeps/" + sw.name;
  for (const auto& b : string_list(root["base"], "'base'", file)) sw.base.push_back(resolve_relative(file, b));
  sw.overrides = overrides;

  std::vector<Setting> settings;
  if (root["set"] && !root["set"].IsNull()) flatten(root["set"], "", file, settings);
  sw.axes = parse_axes(root["axes"], file);
  sw.name_template = root["point_name"] ? scalar(root["point_name"], "'point_name'", file) : "";
  parse_stages(root, file, sw, settings);

  std::set<std::string> axis_keys;
  for (const auto& a : sw.axes) axis_keys.insert(a.keys.begin(), a.keys.end());
  std::string baseline_origin = file;
  if (const auto report = root["report"]; report && !report.IsNull()) baseline_origin = parse_report(report, file, axis_keys, sw.report);
  if (sw.report.replicate_key.empty() && axis_keys.count("seed")) sw.report.replicate_key = "seed";
  if (const auto res = root["resources"]; res && !res.IsNull()) sw.resources = parse_resources(res, file);
  default_templates(sw);
  expand_points(sw, root["stages"], file, settings, axis_keys);

  if (sw.report.baseline) {
    const auto rows = sw.rows();
    if (std::find(rows.begin(), rows.end(), *sw.report.baseline) == rows.end()) {
      throw ConfigError(baseline_origin + ": report.baseline '" + *sw.report.baseline + "' is not a row of this sweep (rows: " +
                        join(rows, ", ") + ")" + did_you_mean(*sw.report.baseline, rows));
    }
  }
  return sw;
}

const std::vector<std::string>& report_metrics() {
  static const std::vector<std::string> metrics{"gap_pct", "gap_improved_pct", "obj"};
  return metrics;
}

}  // namespace nco::sweep
