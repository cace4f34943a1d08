// nco-gen: writes a dataset drawn from a protocol's training distribution, in the official
// layout of its format (.pkl: MVMoE; .npz: RouteFinder/RL4CO).
#include <torch/types.h>

#include <iostream>

#include "apps/app_common.h"
#include "core/error.h"
#include "core/strings.h"
#include "problem/dataset.h"
#include "problem/env_config.h"
#include "envs/generator.h"

int main(int argc, char** argv) {
  CLI::App cli{"nco-gen: generate a VRP dataset with a protocol's seeded instance generator.\n"
               "Example: nco-gen --protocol mvmoe --variant VRPTW --size 50 --num 1000 --seed 1 --out vrptw50.pkl"};
  nco::app::ConfigArgs config_args;
  nco::app::add_config_options(cli, config_args);
  std::string protocol, out;
  std::vector<std::string> variants;
  int64_t size = 0, num = 0, seed = -1, capacity = -1;
  int threads = 0;
  cli.add_option("--protocol", protocol, "mvmoe or routefinder (overrides env.protocol)");
  cli.add_option("--variant", variants,
                 "variant name(s), e.g. VRPTW or OCVRPBLTW (overrides env.variants); repeat for several: instances drawn "
                 "uniformly among them (.npz only)")
      ->allow_extra_args(false);
  cli.add_option("--size", size, "customers per instance N (overrides env.size)");
  cli.add_option("--num", num, "number of instances to write");
  cli.add_option("--seed", seed, "random seed (overrides seed)");
  cli.add_option("--capacity", capacity, "vehicle capacity; default: the protocol's for N (overrides env.capacity)");
  cli.add_option("--out", out, "output file: .pkl (MVMoE layout, mvmoe protocol) or .npz (RL4CO layout)");
  nco::app::add_threads_option(cli, threads);

  return nco::app::run(cli, argc, argv, [&] {
    std::vector<std::string> flags;
    if (!protocol.empty()) flags.push_back("env.protocol=" + protocol);
    if (!variants.empty()) flags.push_back("env.variants=[" + nco::join(variants, ",") + "]");
    if (size > 0) flags.push_back("env.size=" + std::to_string(size));
    if (seed >= 0) flags.push_back("seed=" + std::to_string(seed));
    if (capacity >= 0) flags.push_back("env.capacity=" + std::to_string(capacity));
    const nco::Config config = nco::app::load_config(config_args, flags);
    if (config_args.dump) {
      std::cout << config.dump();
      return 0;
    }
    if (out.empty()) throw nco::ConfigError("--out is required (a .pkl or .npz file)");
    if (num < 1) throw nco::ConfigError("--num must be a positive number of instances");
    nco::app::configure_threads(threads);
    const nco::EnvConfig env = nco::read_env_config(config);
    const nco::FileFormat format = nco::format_of(out);
    if (format == nco::FileFormat::MvmoePickle && env.variants.size() > 1) {
      throw nco::ConfigError("a .pkl file holds one variant; got " + std::to_string(env.variants.size()) +
                             " (write .npz for a mixed set)");
    }
    auto gen = at::make_generator<at::CPUGeneratorImpl>(static_cast<uint64_t>(config.get_int("seed")));
    const nco::GeneratorOptions options{env.protocol, env.size, env.capacity, env.duration_limit_cap};
    // One batch for the whole file: under the mvmoe protocol it shares one set of backhaul
    // customers, as the official dataset files do.
    const auto per_instance = env.variants.size() == 1
                                  ? std::vector<nco::Variant>(static_cast<std::size_t>(num), env.variants.front())
                                  : nco::sample_variants(env.variants, num, gen);
    const nco::Instance batch = nco::generate(options, per_instance, gen);
    const auto units = format == nco::FileFormat::MvmoePickle ? nco::Instance::DemandUnits::Capacity
                                                                : nco::Instance::DemandUnits::Normalised;
    nco::InstanceSet set = batch.to_set(units);
    set.source = out;
    nco::save_instances(out, set);
    std::vector<std::string> names;
    for (const auto& v : env.variants) names.push_back(v.name());
    std::cout << "wrote " << num << " instances (" << nco::join(names, ", ") << ", N=" << env.size << ", "
              << nco::protocol_name(env.protocol) << " protocol, capacity " << nco::generator_capacity(options)
              << ", seed " << config.get_int("seed") << ") to " << out << "\n";
    return 0;
  });
}
