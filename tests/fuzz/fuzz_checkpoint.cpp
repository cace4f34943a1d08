// Fuzzes what `nco-train --resume` reads from checkpoints/last.pt: the archive, every field of the
// training checkpoint, the model it describes, the stored configuration and the optimizer state.
// Any input must load or raise nco::Error (or, from torch's own optimizer reader, c10::Error,
// which resume reports as a DataError); nothing may crash or allocate without bound.
// NCO_FUZZ_VERBOSE=1 prints why each input was rejected.
#include <torch/types.h>
#include <torch/serialize.h>

#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstdint>
#include <sstream>
#include <string>

#include "core/error.h"
#include "io/torch_archive.h"
#include "models/builtins/builtins.h"
#include "config/run_config.h"
#include "config/train_config.h"
#include "train/train_step.h"
#include "train/training_checkpoint.h"

// The stored configuration names a backbone and a strategy: the catalog must hold them.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  nco::model::register_builtins();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const nco::io::TorchArchiveReader archive(std::string(reinterpret_cast<const char*>(data), size), "last.pt");
    const nco::train::TrainingCheckpoint cp = nco::train::read_training_checkpoint(archive, "last.pt");
    (void)nco::Config::from_yaml(nco::run_config_schema(), cp.config, "last.pt: field 'config'");
    const auto optimizer = nco::train::make_optimizer(nco::train::TrainConfig{}, *cp.model);
    torch::serialize::InputArchive in;
    std::istringstream bytes(cp.optimizer);
    in.load_from(bytes);
    optimizer->load(in);
    if (std::getenv("NCO_FUZZ_VERBOSE")) std::fprintf(stderr, "loaded\n");
  } catch (const nco::Error& e) {
    if (std::getenv("NCO_FUZZ_VERBOSE")) std::fprintf(stderr, "rejected: %s\n", e.what());
  } catch (const c10::Error& e) {
    if (std::getenv("NCO_FUZZ_VERBOSE")) std::fprintf(stderr, "rejected by torch: %s\n", e.what_without_backtrace());
  }
  return 0;
}
