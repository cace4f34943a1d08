#include "problem/instance_files.h"

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "problem/benchmark_files.h"
#include "problem/dataset.h"

namespace nco {

namespace {

InstanceFile read_official(const std::string& path, const InstanceFileOptions& o) {
  LoadOptions load;
  load.protocol = o.protocol;
  load.variant = o.variant;
  load.offset = o.offset;
  load.num = o.num;
  InstanceFile out;
  out.instances = load_instances(path, load);
  // The whole file: every reference, so that a reference file of another length is reported as
  // such (nco-eval); a slice: the references of the slice.
  if (!o.reference.empty()) {
    const bool whole = o.offset == 0 && o.num < 0;
    out.references = whole ? load_solutions(o.reference) : load_solutions(o.reference, o.offset, out.instances.num);
  }
  return out;
}

InstanceFile from_benchmark(BenchmarkSet bench, const std::string& path, const InstanceFileOptions& o) {
  InstanceFile out;
  const int64_t total = bench.instances.num;
  if (o.offset < 0 || o.offset >= total || (o.num >= 0 && o.offset + o.num > total)) {
    throw ConfigError(path + ": holds " + std::to_string(total) + " instance(s); offset " + std::to_string(o.offset) +
                      (o.num >= 0 ? " and num " + std::to_string(o.num) : std::string()) + " go past its end");
  }
  const int64_t count = o.num >= 0 ? o.num : total - o.offset;
  out.instances = bench.instances.slice(o.offset, count);
  if (bench.references) out.references = bench.references->slice(o.offset, count);
  out.cost_scale = bench.cost_scale;
  out.cost_rounding_scale = bench.cost_rounding_scale;
  return out;
}

InstanceFile read_vrp(const std::string& path, const InstanceFileOptions& o) {
  return from_benchmark(read_cvrplib(path, o.reference, o.protocol.value_or(Protocol::Mvmoe)), path, o);
}

InstanceFile read_txt(const std::string& path, const InstanceFileOptions& o) {
  const Protocol protocol = o.protocol.value_or(Protocol::Mvmoe);
  if (!is_lkh_text(path)) return from_benchmark(read_solomon(path, o.reference, protocol), path, o);
  if (!o.reference.empty()) throw ConfigError(o.reference + ": " + path + " carries its own LKH tours; give no reference for it");
  return from_benchmark(read_lkh_text(path, protocol), path, o);
}

const InstanceFormat kFormats[] = {
    {".pkl", "MVMoE's pickled test sets", false, read_official},
    {".npz", "RL4CO's / RouteFinder's arrays", true, read_official},
    {".vrp", "a CVRPLib instance (with its .sol as reference)", true, read_vrp},
    {".txt", "a Solomon VRPTW instance, or ReLD's LKH text sets (with their tours)", true, read_txt},
};

}  // namespace

const InstanceFormat& instance_format_of(const std::string& path) {
  for (const auto& f : kFormats) {
    if (ends_with(path, f.extension)) return f;
  }
  throw DataError(path + ": unknown instance file format (expected " + instance_formats() + ")");
}

std::string instance_formats() {
  std::vector<std::string> parts;
  for (const auto& f : kFormats) parts.push_back(std::string(f.extension) + ": " + f.description);
  return join(parts, "; ");
}

InstanceFile read_instance_file(const std::string& path, const InstanceFileOptions& options) {
  const InstanceFormat& format = instance_format_of(path);
  if (!file_exists(path)) throw DataError(path + ": no such file");
  return format.read(path, options);
}

}  // namespace nco
