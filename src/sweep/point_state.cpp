#include "sweep/point_state.h"

#include <map>

#include <yaml-cpp/yaml.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/sha256.h"
#include "core/strings.h"

namespace nco::sweep {

std::string sha256_hex(const std::string& text) {
  Sha256 sha;
  sha.update(text);
  return sha.hex();
}

std::optional<PointRecord> read_point_record(const std::string& dir) {
  const std::string path = point_files::record(dir);
  if (!file_exists(path)) return std::nullopt;
  YAML::Node root;
  try {
    root = YAML::Load(read_file(path));
  } catch (const YAML::Exception& e) {
    throw DataError(path + ": not a point record (" + e.msg + "); delete it to run the point again");
  }
  if (!root.IsMap()) throw DataError(path + ": not a point record (expected a mapping); delete it to run the point again");
  auto text = [&](const char* key, bool required) -> std::string {
    const YAML::Node n = root[key];
    if (!n || n.IsNull()) {
      if (required) throw DataError(path + ": field '" + key + "' is missing; delete the file to run the point again");
      return "";
    }
    if (!n.IsScalar()) throw DataError(path + ": field '" + key + "' must be a plain value");
    return n.Scalar();
  };
  auto number = [&](const char* key) -> double {
    const std::string t = text(key, false);
    if (t.empty()) return 0.0;
    const auto v = parse_double(t);
    if (!v) throw DataError(path + ": field '" + std::string(key) + "' is not a number: '" + t + "'");
    return *v;
  };
  PointRecord r;
  r.status = text("status", true);
  if (r.status != "done" && r.status != "failed") throw DataError(path + ": field 'status' is '" + r.status + "' (done or failed)");
  r.fingerprint = text("fingerprint", true);
  r.parameters = static_cast<int64_t>(number("parameters"));
  r.train_seconds = number("train_seconds");
  r.eval_seconds = number("eval_seconds");
  r.weights_sha256 = text("weights_sha256", false);
  r.error = text("error", false);
  return r;
}

void write_point_record(const std::string& dir, const PointRecord& r) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "status" << YAML::Value << r.status;
  out << YAML::Key << "fingerprint" << YAML::Value << r.fingerprint;
  out << YAML::Key << "parameters" << YAML::Value << r.parameters;
  out << YAML::Key << "train_seconds" << YAML::Value << format_double(r.train_seconds);
  out << YAML::Key << "eval_seconds" << YAML::Value << format_double(r.eval_seconds);
  if (!r.weights_sha256.empty()) out << YAML::Key << "weights_sha256" << YAML::Value << r.weights_sha256;
  if (!r.error.empty()) out << YAML::Key << "error" << YAML::Value << YAML::DoubleQuoted << r.error;
  out << YAML::EndMap;
  write_file_atomic(point_files::record(dir), std::string(out.c_str()) + "\n");
}

std::string status_name(PointStatus status) {
  switch (status) {
    case PointStatus::New: return "new";
    case PointStatus::Partial: return "partial";
    case PointStatus::Done: return "done";
    case PointStatus::Failed: return "failed";
    case PointStatus::Changed: return "changed";
  }
  return "?";
}

std::vector<std::string> fingerprint_changes(const std::string& before, const std::string& after) {
  auto parse = [](const std::string& text) {
    std::map<std::string, std::string> out;
    for (const auto& line : split(text, '\n')) {
      const auto colon = line.find(": ");
      if (colon != std::string::npos) out[line.substr(0, colon)] = line.substr(colon + 2);
    }
    return out;
  };
  const auto a = parse(before), b = parse(after);
  std::vector<std::string> out;
  for (const auto& [key, value] : b) {
    const auto it = a.find(key);
    if (it == a.end()) out.push_back(key + ": (default) -> " + value);
    else if (it->second != value) out.push_back(key + ": " + it->second + " -> " + value);
  }
  for (const auto& [key, value] : a) {
    if (!b.count(key)) out.push_back(key + ": " + value + " -> (default)");
  }
  return out;
}

PointState inspect_point(const std::string& dir, const std::string& fingerprint_text, bool needs_model, bool needs_gaps) {
  PointState state;
  const std::string stored_path = point_files::fingerprint(dir);
  const bool started = file_exists(stored_path) || file_exists(point_files::record(dir)) || file_exists(point_files::checkpoint(dir)) ||
                       file_exists(point_files::model(dir)) || file_exists(dir + "/config.resolved.yaml");
  if (!started) return state;
  if (file_exists(stored_path)) {
    const std::string stored = read_file(stored_path);
    if (stored != fingerprint_text) {
      state.status = PointStatus::Changed;
      state.changes = fingerprint_changes(stored, fingerprint_text);
      return state;
    }
  }
  const auto& record = state.record = read_point_record(dir);
  if (record && record->status == "failed") {
    state.status = PointStatus::Failed;
    state.error = record->error;
    return state;
  }
  // A trained point's record carries its weights digest: the model file itself may have been
  // left out of a committed results directory.
  const bool trained = file_exists(point_files::model(dir)) || (record && !record->weights_sha256.empty());
  const bool outputs = (!needs_model || trained) && (!needs_gaps || file_exists(point_files::gaps(dir)));
  if (record && record->status == "done" && record->fingerprint == sha256_hex(fingerprint_text) && outputs) {
    state.status = PointStatus::Done;
    return state;
  }
  state.status = PointStatus::Partial;
  return state;
}

bool analysis_current(const std::string& dir, const std::string& analysis_fingerprint_text) {
  const std::string marker = point_files::analysis_marker(dir);
  return file_exists(marker) && read_file(marker) == analysis_fingerprint_text;
}

}  // namespace nco::sweep
