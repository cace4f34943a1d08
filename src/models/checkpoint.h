// Model files. Ours: a PyTorch zip archive (Python's torch.load reads it) holding
//   {'format': 'nco-model', 'version': 1, 'config': [key=value, ...], 'model': {name: tensor}}
// Official ones: MTPOMO, MVMoE, MVMoE-L, ReLD and CaDA as a torch.save'd dict whose
// 'model_state_dict' is an OrderedDict under the official parameter names, or a plain
// {name: tensor} dict; RF-TE as RL4CO's plain policy state dict or a Lightning checkpoint. Our
// modules carry the official names, so a state dict maps name for name; loading is strict and
// reports every missing, unexpected or mis-shaped tensor.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "io/torch_archive.h"
#include "models/model.h"

namespace nco::model {

using NamedTensors = std::vector<std::pair<std::string, at::Tensor>>;

/// The tensor called `name`, or null.
const at::Tensor* find_tensor(const NamedTensors& state, const std::string& name);

/// Parameters and buffers in registration order (what state_dict() gives in PyTorch).
NamedTensors state_dict(const torch::nn::Module& model);

/// Copies `state` into `model`. Throws DataError naming `source` and listing every missing,
/// unexpected and mis-shaped tensor.
void load_state_dict(torch::nn::Module& model, const NamedTensors& state, const std::string& source);

/// The named tensors of a torch archive: the file's dict itself, or the dict under
/// 'model_state_dict' (official) or 'model' (ours), or a Lightning checkpoint's 'state_dict'
/// entries under 'policy.' (RL4CO; the prefix removed). Throws DataError if it holds none.
NamedTensors read_state_dict(const std::string& path);

/// The architecture an official state dict implies for `backbone`, in its official layout
/// (BackboneInfo::official): embedding size, layers, experts, FFN width and kind, context width,
/// norm, decoder kind; the head count, which tensors do not determine, comes from `heads`.
/// Throws DataError naming `source` and the tensor if the tensors do not fit the backbone.
ModelConfig infer_official_config(const NamedTensors& state, const std::string& backbone, int64_t heads,
                                  const std::string& source);

struct LoadedModel {
  std::shared_ptr<RoutingModelImpl> model;
  ModelConfig config;
};

/// An official checkpoint as a model of `backbone` (architecture inferred from its tensors).
LoadedModel load_official(const std::string& path, const std::string& backbone, int64_t heads = 8);

/// Our model file.
void save_model(const std::string& path, const RoutingModelImpl& model, const ModelConfig& config);
/// An nco model file or training checkpoint (both carry 'model_config' and 'model').
LoadedModel load_model(const std::string& path);

/// The entries model files and training checkpoints share, written as key/value pairs into the
/// dict currently open in `w`'s pickle: 'model_config' (key=value lines) and 'model' (tensors).
void write_model_entries(io::TorchArchiveWriter& w, const RoutingModelImpl& model, const ModelConfig& config);
/// Reads them back from an archive's root dict (building the model).
LoadedModel read_model_entries(const io::TorchArchiveReader& archive, const std::string& path);

/// Tensor <-> archive record conversions.
at::Tensor tensor_from_record(const io::TensorRecord& record);
void write_tensor(io::TorchArchiveWriter& w, const at::Tensor& t);

/// The official layout of the model's backbone, written atomically: for the POMO family and
/// CaDA what their Testers load, {'epoch', 'problem', 'model_state_dict': OrderedDict}; for
/// RF-TE the plain policy state dict RL4CO's load_state_dict takes.
void save_official(const std::string& path, const RoutingModelImpl& model, int64_t epoch = 0,
                   const std::string& problem = "Train_ALL");

}  // namespace nco::model
