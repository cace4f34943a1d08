// nco-train: YAML-configured multi-task POMO training. The last line of a finished run is
// "weights sha256: HEX"; SIGINT/SIGTERM save a checkpoint and stop (exit 128 + signal), and
// --resume continues bitwise where the run would have been.
#include <torch/torch.h>

#include <ctime>
#include <iostream>

#include "apps/app_common.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "envs/env_config.h"
#include "models/model.h"
#include "train/run_config.h"
#include "train/train_config.h"
#include "train/trainer.h"

namespace {

std::string default_run_dir(const nco::Config& config) {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
  return "runs/" + config.get_string("run.name") + "-" + stamp;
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
  cli.add_option("--resume", resume, "continue the run in this directory from its last checkpoint (its stored config "
                                     "is used; any --config/overrides given must agree with it)");
  cli.add_flag("--describe", describe, "print the model's modules and, last, 'parameters: N'; then exit without training");

  return nco::app::run(cli, argc, argv, [&] {
    const nco::ConfigSchema& schema = nco::run_config_schema();
    nco::Config config(schema);
    if (!resume.empty()) {
      const auto dir = nco::train::RunDirectory::existing(resume);
      config = nco::Config::from_yaml(schema, nco::read_file(dir.config()), dir.config());
      if (!config_args.files.empty() || !config_args.overrides.empty()) {
        const nco::Config given = nco::app::load_config(config_args);
        const auto diff = config.differences(given);
        if (!diff.empty()) {
          throw nco::ConfigError("--resume " + resume + ": the given configuration differs from the run's (" +
                                 nco::join(diff, "; ") + ")");
        }
      }
    } else {
      config = nco::app::load_config(config_args);
    }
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
    nco::train::TrainResult result;
    if (!resume.empty()) {
      result = nco::train::train(config, nco::train::RunDirectory::existing(resume), true);
    } else {
      if (config.is_null("run.dir")) config.set("run.dir", default_run_dir(config), "nco-train (default run directory)");
      result = nco::train::train(config, nco::train::RunDirectory::create(config.get_string("run.dir")), false);
    }
    if (!result.finished) return 128 + result.stop_signal;
    std::cout << "weights sha256: " << result.digest << "\n";
    return 0;
  });
}
