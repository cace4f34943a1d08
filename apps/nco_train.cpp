// nco-train: YAML-configured multi-task POMO training. The last line of a finished run is
// "weights sha256: HEX"; SIGINT/SIGTERM save a checkpoint and stop (exit 128 + signal), and
// --resume continues bitwise where the run would have been. --nproc N runs N data-parallel
// workers on this machine; torchrun's variables (RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT) make
// a process one rank of a run across machines.
#include <torch/types.h>

#include <ctime>
#include <iostream>

#include "apps/app_common.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "problem/env_config.h"
#include "models/model.h"
#include "runtime/distributed.h"
#include "runtime/launcher.h"
#include "config/run_config.h"
#include "config/train_config.h"
#include "train/trainer.h"

namespace {

std::string default_run_dir(const nco::Config& config) {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
  return "runs/" + config.get_string("run.name") + "-" + stamp;
}

// The run's configuration: a resumed run's stored one (any given files/overrides must agree with
// it), else the given files and overrides.
nco::Config resolve_config(const std::string& resume, const nco::app::ConfigArgs& config_args) {
  if (resume.empty()) return nco::app::load_config(config_args);
  const nco::ConfigSchema& schema = nco::run_config_schema();
  const auto dir = nco::train::RunDirectory::existing(resume);
  nco::Config config = nco::Config::from_yaml(schema, nco::read_file(dir.config()), dir.config());
  if (!config_args.files.empty() || !config_args.overrides.empty()) {
    const nco::Config given = nco::app::load_config(config_args);
    const auto diff = config.differences(given);
    if (!diff.empty()) {
      throw nco::ConfigError("--resume " + resume + ": the given configuration differs from the run's (" + nco::join(diff, "; ") +
                             ")");
    }
  }
  return config;
}

// This process's rank in a launched run (torchrun's variables), with the config's timeout.
nco::train::DistributedOptions distributed_options(const nco::Config& config) {
  auto o = nco::train::distributed_from_environment();
  o.timeout = std::chrono::seconds(config.get_int_at_least("train.dist_timeout", 1));
  return o;
}

// Trains in this process (alone, or as one rank of `dist`); returns the exit code.
int train_here(nco::Config& config, const std::string& resume, const nco::train::DistributedOptions& dist) {
  std::unique_ptr<nco::train::Communicator> communicator;
  if (dist.world > 1) {
    if (config.get_int("train.shards") == 0) config.set("train.shards", std::to_string(dist.world), "nco-train (one shard per rank)");
    communicator = std::make_unique<nco::train::Communicator>(dist);
  }
  const bool writer = dist.rank == 0;
  nco::train::TrainResult result;
  if (!resume.empty()) {
    result = nco::train::train(config, nco::train::RunDirectory::existing(resume), true, communicator.get());
  } else {
    const std::string dir = config.get_string("run.dir");
    // Rank 0 creates the run directory; the others only read what it writes.
    result = nco::train::train(config, writer ? nco::train::RunDirectory::create(dir) : nco::train::RunDirectory::at(dir), false,
                               communicator.get());
  }
  if (!result.finished) return 128 + result.stop_signal;
  if (writer) std::cout << "weights sha256: " << result.digest << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"nco-train: train a routing model from a YAML configuration.\n"
               "  nco-train --config configs/mvmoe_carm.yaml [key=value ...]\n"
               "  nco-train --resume runs/mvmoe_carm-20261212-101500\n"
               "A run directory holds config.resolved.yaml, log.txt, metrics.csv, validation.csv, checkpoints/ and, at the "
               "end, model.pt and weights.sha256."};
  nco::app::ConfigArgs config_args;
  nco::app::add_config_options(cli, config_args);
  std::string resume;
  bool describe = false;
  int nproc = 1;
  cli.add_option("--resume", resume, "continue the run in this directory from its last checkpoint (its stored config "
                                     "is used; any --config/overrides given must agree with it)");
  cli.add_flag("--describe", describe, "print the model's modules and, last, 'parameters: N'; then exit without training");
  auto* nproc_opt = cli.add_option("--nproc", nproc, "data-parallel workers on this machine (one shard of every batch each, on loopback); the "
                                   "weights equal a single process with train.shards=N. Across machines, start one "
                                   "process per rank with RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT set instead (default: train.nproc)")
      ->default_val(1)
      ->check(CLI::PositiveNumber);

  return nco::app::run(cli, argc, argv, [&] {
    nco::Config config = resolve_config(resume, config_args);
    if (config_args.dump) {
      std::cout << config.dump();
      return 0;
    }
    // Check every section before anything is created or trained.
    const nco::EnvConfig env = nco::read_env_config(config);
    const auto model_config = nco::model::read_model_config(config, env.protocol, env.variants);
    (void)nco::train::read_train_config(config, env.protocol);
    if (describe) {
      std::cout << nco::model::describe(*nco::model::build_model(model_config));
      return 0;
    }
    if (resume.empty() && config.is_null("run.dir")) config.set("run.dir", default_run_dir(config), "nco-train (default run directory)");
    const nco::train::DistributedOptions dist = distributed_options(config);
    if (*nproc_opt && dist.world > 1) {
      throw nco::ConfigError("--nproc: this process is already rank " + std::to_string(dist.rank) + " of a launched run");
    }
    if (!*nproc_opt) nproc = static_cast<int>(config.get_int_at_least("train.nproc", 1));
    if (nproc > 1 && dist.world == 1) {
      // The workers get this command line, with the run directory fixed for all of them.
      std::vector<std::string> args = nco::train::worker_arguments(argc, argv);
      if (resume.empty()) args.push_back("run.dir=" + config.get_string("run.dir"));
      return nco::train::launch_local_workers(nproc, args);
    }
    return train_here(config, resume, dist);
  });
}
