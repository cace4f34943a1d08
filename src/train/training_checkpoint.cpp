#include "train/training_checkpoint.h"

#include "core/error.h"
#include "core/strings.h"
#include "models/checkpoint.h"

namespace nco::train {

namespace pk = io::pickle;

TrainingCheckpoint read_training_checkpoint(const io::TorchArchiveReader& archive, const std::string& path) {
  auto field = [&](const pk::Value& dict, const std::string& section, const char* key) -> const pk::Value& {
    const pk::Value* v = dict.find(key);
    if (!v) {
      throw DataError(path + ": not a complete training checkpoint (no field '" + (section.empty() ? "" : section + ".") + key + "')");
    }
    return *v;
  };
  const pk::Value& root = archive.root();
  if (field(root, "", "format").text != "nco-checkpoint") throw DataError(path + ": not a training checkpoint (field 'format')");
  TrainingCheckpoint s;
  s.config = field(root, "", "config").text;
  s.model = model::read_model_entries(archive, path).model;
  s.optimizer = field(root, "", "optimizer").text;
  s.rng = model::tensor_from_record(archive.tensor(field(root, "", "rng"), path + ": field 'rng'"));
  auto integer = [&](const pk::Value& dict, const char* section, const char* key) {
    return pk::integer(field(dict, section, key), path + ": field '" + section + "." + key + "'");
  };
  auto number = [&](const pk::Value& dict, const char* section, const char* key) {
    return pk::number(field(dict, section, key), path + ": field '" + section + "." + key + "'");
  };
  const pk::Value& progress = field(root, "", "progress");
  s.position.epoch = integer(progress, "progress", "epoch");
  s.position.batch = integer(progress, "progress", "batch");
  s.position.step = integer(progress, "progress", "step");
  s.position.instances = integer(progress, "progress", "instances");
  s.position.elapsed = number(progress, "progress", "elapsed");
  if (s.position.epoch < 1 || s.position.batch < 0 || s.position.step < 0 || s.position.instances < 0) {
    throw DataError(path + ": field 'progress' holds an impossible position (epoch " + std::to_string(s.position.epoch) + ", batch " +
                    std::to_string(s.position.batch) + ", step " + std::to_string(s.position.step) + ")");
  }
  const pk::Value& interval = field(root, "", "interval");
  s.interval.reward = number(interval, "interval", "reward");
  s.interval.best = number(interval, "interval", "best");
  s.interval.loss = number(interval, "interval", "loss");
  s.interval.aux = number(interval, "interval", "aux");
  s.interval.grad = number(interval, "interval", "grad");
  s.interval.count = integer(interval, "interval", "count");
  s.interval.instances = integer(interval, "interval", "instances");
  const std::string variants = field(interval, "interval", "variants").text;
  if (!variants.empty()) s.interval.variants = split(variants, '|');
  for (const auto& [key, value] : archive.items(field(root, "", "reward_means"), path + ": field 'reward_means'")) {
    const auto k = parse_int(key);
    if (!k) throw DataError(path + ": field 'reward_means': key '" + key + "' is not an integer");
    s.reward_means[static_cast<int>(*k)] = pk::number(*value, path + ": field 'reward_means." + key + "'");
  }
  const int64_t metrics_rows = pk::integer(field(root, "", "metrics_rows"), path + ": field 'metrics_rows'");
  const int64_t validation_rows = pk::integer(field(root, "", "validation_rows"), path + ": field 'validation_rows'");
  if (metrics_rows < 0 || validation_rows < 0) throw DataError(path + ": negative row counts");
  s.metrics_rows = static_cast<std::size_t>(metrics_rows);
  s.validation_rows = static_cast<std::size_t>(validation_rows);
  return s;
}

TrainingCheckpoint read_training_checkpoint(const std::string& path) {
  return read_training_checkpoint(io::TorchArchiveReader::open(path), path);
}

}  // namespace nco::train
