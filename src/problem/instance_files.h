// Every instance-file format nco reads, in one table: nco-eval's datasets, nco-solve's --data and
// nco-check's --data all go through read_instance_file, so the apps accept the same formats, list
// them from the same table and refuse any other file with the same error.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "problem/instance_set.h"
#include "problem/solutions.h"

namespace nco {

/// What an instance file gives: its instances and, where it has them, reference solutions.
struct InstanceFile {
  InstanceSet instances;
  /// From the reference file given, or carried by the file itself (ReLD's LKH text), in the file's
  /// cost units.
  std::optional<SolutionSet> references;
  /// Cost in the file's units = env cost x cost_scale (CVRPLib: 1000; Solomon: its scaler).
  double cost_scale = 1.0;
  /// > 0: the file's costs round every segment as round(len x s) / s (CVRPLib, Solomon).
  double cost_rounding_scale = 0.0;
};

struct InstanceFileOptions {
  std::optional<Protocol> protocol;  ///< default: the format's (.pkl and benchmark files: mvmoe; .npz: routefinder)
  /// The variant of a file that does not record it (.pkl; default: from the file name); a file
  /// that records its variants (.npz) is checked against it.
  std::optional<Variant> variant;
  std::string reference;             ///< reference solutions ("" none): .pkl/.npz, or the .sol of a .vrp / Solomon file
  int64_t offset = 0;
  int64_t num = -1;                  ///< -1: all from offset
};

/// One format of the table.
struct InstanceFormat {
  const char* extension;    ///< ".pkl"
  const char* description;  ///< for help texts
  bool records_variant;     ///< the file says which variant each instance is (or has one intrinsic variant)
  InstanceFile (*read)(const std::string& path, const InstanceFileOptions& options);
};

/// The format of `path`, by its extension. Throws DataError naming the file and every format.
const InstanceFormat& instance_format_of(const std::string& path);

/// ".pkl (MVMoE), .npz (RL4CO), ..." for help texts.
std::string instance_formats();

/// Reads, validates and slices an instance file (and its reference solutions). Throws
/// DataError / ConfigError naming the file.
InstanceFile read_instance_file(const std::string& path, const InstanceFileOptions& options = {});

}  // namespace nco
