#include "train/suites.h"

#include <algorithm>
#include <dirent.h>

#include "core/error.h"
#include "core/strings.h"

namespace nco::train {

namespace {

struct SuiteInfo {
  const char* name;
  const char* help;
};

const SuiteInfo kSuites[] = {
    {"mvmoe50", "the 16 MVMoE variants at N=50, references as the official Tester picks them (hgs for CVRP/VRPTW, "
                "or_tools_200s otherwise)"},
    {"mvmoe100", "the 16 MVMoE variants at N=100 (hgs CVRP/VRPTW, lkh OVRP/VRPL, or_tools_400s otherwise); sets "
                 "whose instance file is absent are skipped with a warning"},
    {"routefinder50", "the 24 RouteFinder variants at N=50: routefinder/<v>/test/50.npz with PyVRP references"},
    {"routefinder100", "the 24 RouteFinder variants at N=100 (the paper's RF/CaDA tables; MB = unseen variants)"},
    {"large", "generated CVRP, VRPL, VRPTW, OVRP, OVRPTW, VRPB at N=200/500/1000, capacity 50 (the paper's "
              "scalability table; no references unless you supply them with --data/--reference)"},
    {"reld_lkh", "ReLD's CVRP200 (capacity 80) and CVRP500 (capacity 100) sets with their LKH tours"},
    {"cvrplib-x", "every CVRPLib X instance in cvrplib-x/ against its best-known solution (rounded edge costs)"},
    {"solomon", "every Solomon instance in solomon/ (no reference unless a <name>.sol sits next to it)"},
};

std::string lower(const std::string& s) { return to_lower(s); }

// The reference solver the official Tester uses per variant (spec/mvmoe.md §0).
std::string mvmoe_reference(const Variant& v, int64_t size) {
  const std::string name = v.name();
  if (name == "CVRP" || name == "VRPTW") return "hgs";
  if (size == 100 && (name == "OVRP" || name == "VRPL")) return "lkh";
  return size == 50 ? "or_tools_200s" : "or_tools_400s";
}

std::vector<std::string> files_with_suffix(const std::string& dir, const std::string& suffix) {
  std::vector<std::string> out;
  DIR* d = opendir(dir.c_str());
  if (!d) throw ConfigError(dir + ": no such folder (set data.root to your copy of the published data)");
  while (const dirent* e = readdir(d)) {
    const std::string name = e->d_name;
    if (ends_with(name, suffix)) out.push_back(name);
  }
  closedir(d);
  std::sort(out.begin(), out.end(), [](const std::string& a, const std::string& b) {
    // X-n101 before X-n1001: by length first, then by name.
    return a.size() != b.size() ? a.size() < b.size() : a < b;
  });
  return out;
}

std::string stem(const std::string& file) { return file.substr(0, file.rfind('.')); }

DatasetSpec file_set(std::string name, std::string data, std::string reference, std::string solver, const Variant& v) {
  DatasetSpec d;
  d.name = std::move(name);
  d.data = std::move(data);
  d.reference = std::move(reference);
  d.ref_name = std::move(solver);
  d.variant = v;
  return d;
}

}  // namespace

std::vector<std::string> suite_names() {
  std::vector<std::string> out;
  for (const auto& s : kSuites) out.push_back(s.name);
  return out;
}

std::string suite_help() {
  std::string out;
  for (const auto& s : kSuites) out += std::string("  ") + s.name + ": " + s.help + "\n";
  return out;
}

std::vector<DatasetSpec> suite_datasets(const std::string& suite, const std::string& root) {
  std::vector<DatasetSpec> out;
  if (suite == "mvmoe50" || suite == "mvmoe100") {
    const int64_t size = suite == "mvmoe50" ? 50 : 100;
    for (const Variant& v : protocol_variants(Protocol::Mvmoe)) {
      const std::string dir = root + "/mvmoe/" + v.name() + "/";
      const std::string tag = lower(v.name()) + std::to_string(size) + "_uniform.pkl";
      const std::string solver = mvmoe_reference(v, size);
      out.push_back(file_set(v.name() + std::to_string(size), dir + tag, dir + solver + "_" + tag, solver, v));
      out.back().skip_if_missing = size == 100;
    }
  } else if (suite == "routefinder50" || suite == "routefinder100") {
    const std::string size = suite == "routefinder50" ? "50" : "100";
    for (const Variant& v : protocol_variants(Protocol::RouteFinder)) {
      const std::string dir = root + "/routefinder/" + lower(v.name()) + "/test/";
      out.push_back(file_set(v.name() + size, dir + size + ".npz", dir + size + "_sol_pyvrp.npz", "pyvrp", v));
    }
  } else if (suite == "large") {
    for (const char* name : {"CVRP", "VRPL", "VRPTW", "OVRP", "OVRPTW", "VRPB"}) {
      for (const int64_t size : {200, 500, 1000}) {
        DatasetSpec d = file_set(std::string(name) + std::to_string(size), "", "", "", Variant::parse(name));
        d.generated_size = size;
        d.generated_capacity = 50;
        out.push_back(d);
      }
    }
  } else if (suite == "reld_lkh") {
    for (const char* size : {"200", "500"}) {
      out.push_back(file_set(std::string("CVRP") + size + "-lkh", root + "/reld/vrp" + size + "_test_lkh.txt", "", "lkh",
                             Variant::parse("CVRP")));
    }
  } else if (suite == "cvrplib-x") {
    const std::string dir = root + "/cvrplib-x/";
    for (const auto& f : files_with_suffix(dir, ".vrp")) {
      out.push_back(file_set(stem(f), dir + f, dir + stem(f) + ".sol", "bks", Variant::parse("CVRP")));
    }
  } else if (suite == "solomon") {
    const std::string dir = root + "/solomon/";
    for (const auto& f : files_with_suffix(dir, ".txt")) {
      out.push_back(file_set(stem(f), dir + f, dir + stem(f) + ".sol", "bks", Variant::parse("VRPTW")));
      out.back().reference_optional = true;
    }
  } else {
    throw ConfigError("unknown suite '" + suite + "': expected one of " + join(suite_names(), ", ") +
                      did_you_mean(suite, suite_names()));
  }
  if (out.empty()) throw ConfigError("suite " + suite + ": no datasets under " + root);
  return out;
}

}  // namespace nco::train
