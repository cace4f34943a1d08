#include "problem/dataset.h"

#include <cctype>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "problem/mvmoe_files.h"
#include "problem/rl4co_files.h"

namespace nco {

FileFormat format_of(const std::string& path) {
  if (ends_with(path, ".pkl")) return FileFormat::MvmoePickle;
  if (ends_with(path, ".npz")) return FileFormat::Rl4coNpz;
  throw DataError(path + ": unknown dataset format (expected a .pkl or .npz file)");
}

Protocol default_protocol(FileFormat format) {
  return format == FileFormat::MvmoePickle ? Protocol::Mvmoe : Protocol::RouteFinder;
}

std::optional<Variant> variant_from_path(const std::string& path) {
  // Scan path components and '_'-separated words from the file name backwards; the first word
  // that is a variant name once trailing digits are dropped wins.
  std::vector<std::string> words;
  for (const auto& component : split(path, '/')) {
    for (auto& w : split(component, '_')) words.push_back(w);
  }
  for (auto it = words.rbegin(); it != words.rend(); ++it) {
    std::string w = *it;
    if (const auto dot = w.find('.'); dot != std::string::npos) w = w.substr(0, dot);
    while (!w.empty() && std::isdigit(static_cast<unsigned char>(w.back()))) w.pop_back();
    if (w.empty()) continue;
    try {
      return Variant::parse(w);
    } catch (const ConfigError&) {
    }
  }
  return std::nullopt;
}

InstanceSet load_instances(const std::string& path, const LoadOptions& options) {
  const FileFormat format = format_of(path);
  const Protocol protocol = options.protocol.value_or(default_protocol(format));
  InstanceSet set;
  if (format == FileFormat::MvmoePickle) {
    if (protocol != Protocol::Mvmoe) {
      throw ConfigError(path + ": .pkl files hold MVMoE-protocol instances; use --protocol mvmoe (or an .npz file)");
    }
    const auto variant = options.variant ? options.variant : variant_from_path(path);
    if (!variant) {
      throw ConfigError(path + ": cannot tell the variant from the file name; name it (e.g. --variant VRPTW)");
    }
    set = read_mvmoe_instances(read_file(path), path, *variant);
  } else {
    set = read_rl4co_instances(io::NpzFile::open(path), protocol);
    if (options.variant) {
      for (int64_t i = 0; i < set.num; ++i) {
        if (set.variants[static_cast<std::size_t>(i)] != *options.variant) {
          throw DataError(path + ": record " + std::to_string(i) + " is a " + set.variants[static_cast<std::size_t>(i)].name() +
                          " instance, not " + options.variant->name());
        }
      }
    }
  }
  return set.slice(options.offset, options.num);
}

SolutionSet load_solutions(const std::string& path, int64_t offset, int64_t num) {
  const SolutionSet all = format_of(path) == FileFormat::MvmoePickle ? read_mvmoe_solutions(read_file(path), path)
                                                                     : read_rl4co_solutions(io::NpzFile::open(path));
  return all.slice(offset, num);
}

void save_instances(const std::string& path, const InstanceSet& set) {
  const std::string bytes =
      format_of(path) == FileFormat::MvmoePickle ? write_mvmoe_instances(set) : write_rl4co_instances(set);
  write_file_atomic(path, bytes);
}

void save_solutions(const std::string& path, const SolutionSet& set) {
  const std::string bytes =
      format_of(path) == FileFormat::MvmoePickle ? write_mvmoe_solutions(set) : write_rl4co_solutions(set);
  write_file_atomic(path, bytes);
}

}  // namespace nco
