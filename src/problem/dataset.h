// Dataset files by extension: .pkl (MVMoE layout) and .npz (RouteFinder/RL4CO layout), for
// instances and for reference solutions. This is the one entry point the apps use.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "problem/instance_set.h"
#include "problem/solutions.h"

namespace nco {

enum class FileFormat { MvmoePickle, Rl4coNpz };

/// By extension; throws DataError for anything but .pkl and .npz.
FileFormat format_of(const std::string& path);

/// The protocol a format's official files belong to (.pkl -> mvmoe, .npz -> routefinder).
Protocol default_protocol(FileFormat format);

/// The variant named in a dataset path, if any: "vrpbltw50_uniform.pkl" -> VRPBLTW,
/// "or_tools_200s_ovrp50_uniform.pkl" -> OVRP, "data/vrpmb/test/100.npz" -> VRPMB.
std::optional<Variant> variant_from_path(const std::string& path);

struct LoadOptions {
  std::optional<Protocol> protocol;  ///< default: the format's
  std::optional<Variant> variant;    ///< .pkl: default inferred from the path; .npz: checked against the keys
  int64_t offset = 0;
  int64_t num = -1;                  ///< -1: all from offset
};

/// Reads, validates and slices an instance file. Throws DataError/ConfigError naming the file.
InstanceSet load_instances(const std::string& path, const LoadOptions& options = {});

/// Reads and slices a solution file.
SolutionSet load_solutions(const std::string& path, int64_t offset = 0, int64_t num = -1);

/// Writes `set` atomically in the format of the path's extension.
void save_instances(const std::string& path, const InstanceSet& set);

/// Writes reference solutions atomically in the format of the path's extension (.pkl: MVMoE's
/// [(cost, tour)] list; .npz: RL4CO's actions and negated costs), readable by load_solutions.
void save_solutions(const std::string& path, const SolutionSet& set);

}  // namespace nco
