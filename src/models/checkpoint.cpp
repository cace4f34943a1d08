#include "models/checkpoint.h"

#include <algorithm>

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>

#include <map>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "io/torch_archive.h"

namespace nco::model {

namespace {

struct DtypeMap {
  io::StorageType storage;
  at::ScalarType scalar;
};

const DtypeMap kDtypes[] = {{io::StorageType::Float, at::kFloat},  {io::StorageType::Double, at::kDouble},
                            {io::StorageType::Long, at::kLong},    {io::StorageType::Int, at::kInt},
                            {io::StorageType::Bool, at::kBool},    {io::StorageType::Byte, at::kByte},
                            {io::StorageType::Char, at::kChar},    {io::StorageType::Short, at::kShort},
                            {io::StorageType::Half, at::kHalf},    {io::StorageType::BFloat16, at::kBFloat16}};

}  // namespace

at::Tensor tensor_from_record(const io::TensorRecord& r) {
  at::ScalarType type = at::kFloat;
  for (const auto& d : kDtypes) {
    if (d.storage == r.type) type = d.scalar;
  }
  const auto storage = torch::from_blob(const_cast<char*>(r.bytes.data()), {r.storage_numel}, torch::TensorOptions().dtype(type));
  return storage.as_strided(r.size, r.stride, r.offset).clone();
}

void write_tensor(io::TorchArchiveWriter& w, const at::Tensor& t) {
  const auto c = t.detach().contiguous().cpu();
  io::StorageType type = io::StorageType::Float;
  bool known = false;
  for (const auto& d : kDtypes) {
    if (d.scalar == c.scalar_type()) type = d.storage, known = true;
  }
  if (!known) throw Error("cannot save a tensor of type " + std::string(c.dtype().name()));
  w.tensor(type, c.sizes().vec(), std::string_view(static_cast<const char*>(c.data_ptr()), c.nbytes()));
}

namespace {

void write_state(io::TorchArchiveWriter& w, const NamedTensors& state) {
  w.pickle().mark();
  for (const auto& [name, t] : state) {
    w.pickle().str(name);
    write_tensor(w, t);
  }
  w.pickle().setitems();
}

NamedTensors tensors_of(const io::TorchArchiveReader& archive, const io::pickle::Value& dict, const std::string& where) {
  NamedTensors out;
  for (const auto& [name, value] : archive.items(dict, where)) {
    if (!io::TorchArchiveReader::is_tensor(*value)) {
      throw DataError(archive.context() + ": " + where + "['" + name + "'] is not a tensor");
    }
    out.emplace_back(name, tensor_from_record(archive.tensor(*value, where + "['" + name + "']")));
  }
  return out;
}

bool all_tensors(const io::TorchArchiveReader& archive, const io::pickle::Value& dict) {
  const auto items = archive.items(dict, "top level");
  if (items.empty()) return false;
  for (const auto& [name, value] : items) {
    if (!io::TorchArchiveReader::is_tensor(*value)) return false;
  }
  return true;
}

std::string shape_text(at::IntArrayRef s) {
  std::vector<std::string> parts;
  for (auto d : s) parts.push_back(std::to_string(d));
  return "[" + join(parts, ", ") + "]";
}

}  // namespace

const at::Tensor* find_tensor(const NamedTensors& state, const std::string& name) {
  for (const auto& [n, t] : state) {
    if (n == name) return &t;
  }
  return nullptr;
}

NamedTensors state_dict(const torch::nn::Module& model) {
  // PyTorch's order: each module's own parameters, then its buffers, then its children.
  NamedTensors out;
  std::function<void(const torch::nn::Module&, const std::string&)> visit = [&](const torch::nn::Module& m,
                                                                                 const std::string& prefix) {
    for (const auto& p : m.named_parameters(false)) out.emplace_back(prefix + p.key(), p.value());
    for (const auto& b : m.named_buffers(false)) out.emplace_back(prefix + b.key(), b.value());
    for (const auto& c : m.named_children()) visit(*c.value(), prefix + c.key() + ".");
  };
  visit(model, "");
  return out;
}

void load_state_dict(torch::nn::Module& model, const NamedTensors& state, const std::string& source) {
  const NamedTensors ours = state_dict(model);
  std::vector<std::string> missing, unexpected, misshaped;
  std::set<std::string> known;
  for (const auto& [name, target] : ours) {
    known.insert(name);
    const at::Tensor* given = find_tensor(state, name);
    if (!given) {
      missing.push_back(name);
    } else if (given->sizes() != target.sizes()) {
      misshaped.push_back(name + " (file " + shape_text(given->sizes()) + ", model " + shape_text(target.sizes()) + ")");
    }
  }
  for (const auto& [name, t] : state) {
    if (!known.count(name)) unexpected.push_back(name);
  }
  if (!missing.empty() || !unexpected.empty() || !misshaped.empty()) {
    std::string msg = source + ": the checkpoint does not fit the model:";
    auto list = [&msg](const char* what, const std::vector<std::string>& names) {
      if (names.empty()) return;
      msg += std::string(" ") + what + " " + std::to_string(names.size()) + " (" + join(names, ", ") + ");";
    };
    list("missing", missing);
    list("unexpected", unexpected);
    list("mis-shaped", misshaped);
    msg.pop_back();
    throw DataError(msg);
  }
  torch::NoGradGuard no_grad;
  for (const auto& [name, target] : ours) const_cast<at::Tensor&>(target).copy_(*find_tensor(state, name));
}

NamedTensors read_state_dict(const std::string& path) {
  const io::TorchArchiveReader archive = io::TorchArchiveReader::open(path);
  const auto& root = archive.root();
  if (all_tensors(archive, root)) return tensors_of(archive, root, "state dict");
  for (const char* key : {"model_state_dict", "model"}) {
    if (const auto* inner = root.find(key)) return tensors_of(archive, *inner, key);
  }
  // A Lightning checkpoint (RL4CO): the module's state dict, the policy's tensors under
  // 'policy.' (RouteFinder's shared baseline has none of its own).
  if (const auto* lightning = root.find("state_dict")) {
    NamedTensors policy;
    for (auto& [name, t] : tensors_of(archive, *lightning, "state_dict")) {
      if (starts_with(name, "policy.")) policy.emplace_back(name.substr(7), std::move(t));
    }
    if (policy.empty()) throw DataError(path + ": a Lightning checkpoint whose 'state_dict' has no 'policy.' tensors");
    return policy;
  }
  throw DataError(path + ": holds no state dict (neither a dict of tensors nor one under 'model_state_dict', 'model' or "
                         "a Lightning 'state_dict')");
}

LoadedModel load_official(const std::string& path, const std::string& backbone, int64_t heads) {
  const auto importable = official_backbone_names();
  if (std::find(importable.begin(), importable.end(), backbone) == importable.end()) {
    throw ConfigError("--backbone " + backbone + ": official checkpoints are read for " + join(importable, ", ") +
                      did_you_mean(backbone, importable));
  }
  const NamedTensors state = read_state_dict(path);
  LoadedModel out;
  out.config = infer_official_config(state, backbone, heads, path);
  out.model = build_model(out.config);
  load_state_dict(*out.model, state, path);
  return out;
}

void write_model_entries(io::TorchArchiveWriter& w, const RoutingModelImpl& model, const ModelConfig& config) {
  auto& p = w.pickle();
  p.str("model_config").empty_list().mark();
  for (const auto& a : model_config_assignments(config)) p.str(a);
  p.appends();
  p.str("model").empty_dict();
  write_state(w, state_dict(model));
}

LoadedModel read_model_entries(const io::TorchArchiveReader& archive, const std::string& path) {
  const auto& root = archive.root();
  const auto* config_list = root.find("model_config");
  const auto* weights = root.find("model");
  if (!config_list || !weights) throw DataError(path + ": no 'model_config' or 'model' entry");
  Config config(model_file_schema());
  for (const auto* item : io::pickle::sequence(*config_list, path + ": model_config")) {
    if (item->kind != io::pickle::Kind::Str) throw DataError(path + ": model_config entries must be strings");
    config.apply_override(item->text);
  }
  LoadedModel out;
  out.config = read_model_config(config, parse_protocol(config.get_string("env.protocol")), {});
  const NamedTensors stored = tensors_of(archive, *weights, "model");
  // Before building: an architecture far larger than the stored tensors cannot load (every
  // backbone has a d x d attention projection, a d x FFN-width layer, one tensor per layer and
  // per expert at least), and a damaged config must not allocate for it.
  int64_t largest = 0;
  for (const auto& [name, t] : stored) largest = std::max(largest, t.numel());
  const auto& c = out.config;
  const auto count = static_cast<int64_t>(stored.size());
  if (c.embedding > largest / c.embedding || c.ff_hidden > largest / c.embedding || c.encoder_layers > count ||
      c.experts > count) {
    throw DataError(path + ": 'model_config' (d=" + std::to_string(c.embedding) + ", FFN " + std::to_string(c.ff_hidden) + ", " +
                    std::to_string(c.encoder_layers) + " layers, " + std::to_string(c.experts) +
                    " experts) does not fit the stored tensors (" + std::to_string(count) + ", the largest of " +
                    std::to_string(largest) + " elements)");
  }
  out.model = build_model(out.config);
  load_state_dict(*out.model, stored, path);
  return out;
}

void save_model(const std::string& path, const RoutingModelImpl& model, const ModelConfig& config) {
  io::TorchArchiveWriter w;
  auto& p = w.pickle();
  p.empty_dict().mark();
  p.str("format").str("nco-model");
  p.str("version").integer(1);
  write_model_entries(w, model, config);
  p.setitems();
  write_file_atomic(path, w.finish("archive"));
}

LoadedModel load_model(const std::string& path) {
  const io::TorchArchiveReader archive = io::TorchArchiveReader::open(path);
  const auto* format = archive.root().find("format");
  const bool ours = format && format->kind == io::pickle::Kind::Str &&
                    (format->text == "nco-model" || format->text == "nco-checkpoint");
  if (!ours) {
    throw DataError(path + ": not an nco model file or checkpoint (no 'format': 'nco-model'); official checkpoints need "
                           "--from official");
  }
  return read_model_entries(archive, path);
}

void save_official(const std::string& path, const RoutingModelImpl& model, int64_t epoch, const std::string& problem) {
  io::TorchArchiveWriter w;
  auto& p = w.pickle();
  if (backbone_info(model.config().backbone).official == OfficialFormat::RouteFinder) {
    // RL4CO's policies load a plain state dict (policy.load_state_dict(torch.load(path))).
    p.empty_dict();
    write_state(w, state_dict(model));
  } else {
    p.empty_dict().mark();
    p.str("epoch").integer(epoch);
    p.str("problem").str(problem);
    p.str("model_state_dict");
    w.ordered_dict();
    write_state(w, state_dict(model));
    p.setitems();
  }
  std::string stem = path.substr(path.find_last_of('/') + 1);
  if (const auto dot = stem.rfind('.'); dot != std::string::npos) stem = stem.substr(0, dot);
  write_file_atomic(path, w.finish(stem.empty() ? "archive" : stem));
}

}  // namespace nco::model
