#include "apps/app_common.h"

#include <ATen/Parallel.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <thread>

#include "core/error.h"
#include "models/builtins/builtins.h"
#include "models/kernels/cpu_isa.h"
#include "config/run_config.h"

namespace nco::app {

namespace {

// Every app's command line lists backbones and strategies in its help and choices, and main()
// builds it before app::run: the catalog is filled before main(), by this object's initializer
// (linked into every app, which all call app::run).
const bool kCatalogFilled = (model::register_builtins(), true);

}  // namespace

int run(CLI::App& cli, int argc, char** argv, const std::function<int()>& body) {
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  }
  spdlog::set_pattern("[%H:%M:%S] %v");
  try {
    // A bad NCO_ISA is one error line at the start, not an exception in some worker thread later.
    model::kernels::active_isa();
    return body();
  } catch (const ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const DataError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitData;
  } catch (const Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitData;
  } catch (const std::exception& e) {
    std::cerr << "error: internal: " << e.what() << "\n";
    return kExitInternal;
  }
}

void add_config_options(CLI::App& cli, ConfigArgs& args) {
  cli.add_option("--config", args.files,
                 "YAML run configuration; repeat to layer files (later ones win). A file may name base files "
                 "under 'extends:'")
      ->type_name("FILE")
      ->allow_extra_args(false);  // one file per --config, so key=value overrides may follow
  cli.add_flag("--dump-config", args.dump, "print the fully resolved configuration (every key) and exit");
  add_list_keys_option(cli, run_config_schema());
  cli.add_option("overrides", args.overrides,
                 "configuration overrides key=value, dotted paths, values as YAML (e.g. env.size=100 "
                 "'env.variants=[CVRP,VRPTW]')")
      ->type_name("KEY=VALUE");
}

void add_list_keys_option(CLI::App& cli, const ConfigSchema& schema) {
  cli.add_flag_callback(
      "--list-keys",
      [&schema]() {
        std::cout << list_keys(schema);
        throw CLI::Success();
      },
      "print every configuration key with its type, default, choices and help, and exit");
}

Config load_config(const ConfigArgs& args, const std::vector<std::string>& flag_overrides) {
  Config config = Config::load(run_config_schema(), args.files, args.overrides);
  for (const auto& o : flag_overrides) config.apply_override(o);
  return config;
}

void configure_threads(int threads) {
  const int n = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  at::set_num_threads(n);
}

void add_threads_option(CLI::App& cli, int& threads) {
  cli.add_option("--threads", threads, "intra-op threads for tensor work; 0 = every core")->default_val(0);
}

}  // namespace nco::app
