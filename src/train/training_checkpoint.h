// A training checkpoint (what nco-train keeps in checkpoints/last.pt): the run's configuration,
// model, optimizer and generator state, and where the run stands. Read and checked whole before
// any of it is applied, so a damaged file is an error naming the file and the field (and the run
// can fall back to the previous checkpoint), never a crash or a half-restored run.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <ATen/core/Tensor.h>

#include "io/torch_archive.h"
#include "models/model.h"

namespace nco::train {

/// Where a run stands; saved with every checkpoint.
struct RunPosition {
  int64_t epoch = 1;      ///< the epoch in progress (1-based)
  int64_t batch = 0;      ///< batches done in it
  int64_t step = 0;       ///< optimizer steps overall
  int64_t instances = 0;  ///< training instances seen overall
  double elapsed = 0;     ///< training seconds overall (previous runs included)
};

/// Running sums of the current metrics interval; saved too, so a resume logs the same rows.
struct MetricsInterval {
  double reward = 0, best = 0, loss = 0, aux = 0, grad = 0;
  int64_t count = 0, instances = 0;
  std::vector<std::string> variants;
};

struct TrainingCheckpoint {
  std::string config;     ///< the run's resolved configuration (YAML)
  std::shared_ptr<model::RoutingModelImpl> model;
  std::string optimizer;  ///< torch's serialized optimizer state
  at::Tensor rng;         ///< the run generator's state
  RunPosition position;
  MetricsInterval interval;
  std::map<int, double> reward_means;  ///< RouteFinder's reward normaliser, per group
  std::size_t metrics_rows = 0, validation_rows = 0;
};

/// Reads a checkpoint. Throws DataError naming `path` and the missing, mistyped or impossible
/// field (the model's architecture must also fit the tensors stored with it).
TrainingCheckpoint read_training_checkpoint(const io::TorchArchiveReader& archive, const std::string& path);
TrainingCheckpoint read_training_checkpoint(const std::string& path);

}  // namespace nco::train
