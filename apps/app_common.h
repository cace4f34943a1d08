// What every nco app shares: error handling and exit codes, the --config / key=value / 
// --dump-config options, thread setup and logging.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/config.h"

namespace nco::app {

/// Parses the command line, then runs `body`. Errors print one line `error: <message>` on
/// stderr and give exit code 2 (usage/config), 3 (data) or 4 (anything else).
int run(CLI::App& cli, int argc, char** argv, const std::function<int()>& body);

/// The config options every configurable app takes.
struct ConfigArgs {
  std::vector<std::string> files;
  std::vector<std::string> overrides;
  bool dump = false;
};

/// Adds --config FILE (repeatable), --dump-config, --list-keys and trailing key=value overrides.
void add_config_options(CLI::App& cli, ConfigArgs& args);

/// Adds --list-keys: print every key of `schema` (type, default, choices, help) and exit 0.
void add_list_keys_option(CLI::App& cli, const ConfigSchema& schema);

/// Loads the run configuration: files, then key=value overrides, then `flag_overrides` (the
/// app's own flags, as key=value, which therefore win).
Config load_config(const ConfigArgs& args, const std::vector<std::string>& flag_overrides = {});

/// Sets the intra-op thread count (0 = every core). LibTorch starts with 1 here.
void configure_threads(int threads);

/// Adds --threads to `cli`, bound to `threads`.
void add_threads_option(CLI::App& cli, int& threads);

}  // namespace nco::app
