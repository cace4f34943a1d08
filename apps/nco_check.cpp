// nco-check: replays reference tours through the environment's rules and reports, per instance,
// feasibility (first violated rule and position), our cost and the stored cost.
#include <torch/types.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "apps/app_common.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/strings.h"
#include "envs/checker.h"
#include "problem/dataset.h"
#include "problem/instance_files.h"
#include "envs/env.h"

namespace {

std::string fixed(double v, int decimals = 6) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// Refused tours by the rule of their first infeasible move (several rules of one move joined by
// '+'), in order of count; and how many exceed their rule by less than 1e-6, which float32
// rounding alone can do (integer demands that fill the vehicle exactly, say).
class RuleCounts {
 public:
  void add(const std::string& rule, double excess) {
    auto it = std::find_if(rules_.begin(), rules_.end(), [&](const Entry& e) { return e.rule == rule; });
    if (it == rules_.end()) it = rules_.insert(rules_.end(), Entry{rule, 0, 0});
    ++it->tours;
    if (excess > 0 && excess < 1e-6) ++it->rounding;
  }
  std::string summary() const {
    if (rules_.empty()) return "";
    std::string out = "; refused by rule:";
    for (const auto& e : sorted()) out += (out.back() == ':' ? " " : ", ") + e.rule + " " + std::to_string(e.tours);
    return out;
  }
  std::string table() const {
    std::string out = "rule                     refused  of which by < 1e-6\n";
    int64_t total = 0;
    for (const auto& e : sorted()) {
      char line[160];
      std::snprintf(line, sizeof line, "%-24s %7lld  %7lld\n", e.rule.c_str(), static_cast<long long>(e.tours),
                    static_cast<long long>(e.rounding));
      out += line;
      total += e.tours;
    }
    char line[96];
    std::snprintf(line, sizeof line, "%-24s %7lld\n", "total", static_cast<long long>(total));
    return out + line;
  }

 private:
  struct Entry {
    std::string rule;
    int64_t tours = 0, rounding = 0;
  };
  std::vector<Entry> sorted() const {
    auto out = rules_;
    std::stable_sort(out.begin(), out.end(), [](const Entry& a, const Entry& b) { return a.tours > b.tours; });
    return out;
  }
  std::vector<Entry> rules_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"nco-check: replay solutions through the env's rules; report feasibility and cost per instance.\n"
               "The last line reads: checked N: F feasible, I infeasible, mean cost C, mean reference R, max abs diff D\n"
               "(and, when some are infeasible, '; refused by rule: R1 n1, R2 n2, ...': each refused tour counted once,\n"
               "under the rule of its first infeasible move, so the counts add up to I).\n"
               "Exit 0 when the check ran (whatever the verdicts), non-zero on bad input."};
  std::string data, solutions, protocol, variant, csv;
  int64_t offset = 0, num = -1, solutions_start = 0;
  bool quiet = false, by_rule = false;
  int threads = 0;
  cli.add_option("--data", data, "instance file (" + nco::instance_formats() + ")")->required();
  cli.add_option("--solutions", solutions, "solution file (.pkl list of (cost, tour) or .npz with actions/costs)")->required();
  cli.add_option("--protocol", protocol, "mvmoe or routefinder; default: .pkl -> mvmoe, .npz -> routefinder");
  cli.add_option("--variant", variant, "variant of a .pkl file; default: from its name (e.g. vrptw50_uniform.pkl)");
  cli.add_option("--offset", offset, "first instance to check")->default_val(0);
  cli.add_option("--num", num, "number of instances to check; default: all from the offset");
  cli.add_option("--solutions-start", solutions_start,
                 "the instance that the solution file's first entry solves (0: the file covers the data from its first "
                 "instance; a file written by nco-solve --offset K --num M starts at K)")
      ->default_val(0)
      ->check(CLI::NonNegativeNumber);
  cli.add_option("--csv", csv, "write the per-instance results as CSV (written atomically; index: the instance's index in --data)");
  cli.add_flag("--quiet", quiet, "print only the summary line");
  cli.add_flag("--by-rule", by_rule, "before the summary line, a table of the refused tours per first violated rule, with how "
                                     "many of them exceed it by less than 1e-6 (float rounding, e.g. an exact capacity fit)");
  nco::app::add_threads_option(cli, threads);

  return nco::app::run(cli, argc, argv, [&] {
    nco::app::configure_threads(threads);
    nco::InstanceFileOptions load;
    if (!protocol.empty()) load.protocol = nco::parse_protocol(protocol);
    if (!variant.empty()) load.variant = nco::Variant::parse(variant);
    load.offset = offset;
    load.num = num;
    if (offset < solutions_start) {
      throw nco::ConfigError("--offset " + std::to_string(offset) + " is before --solutions-start " +
                             std::to_string(solutions_start) + ": " + solutions + " has no solution of those instances");
    }
    const nco::InstanceSet set = nco::read_instance_file(data, load).instances;
    const nco::SolutionSet sols = nco::load_solutions(solutions, offset - solutions_start, set.num);
    const nco::Instance instances = nco::Instance::from_set(set);
    nco::check_servable(instances);
    const auto records = nco::check_solutions(instances, sols);

    nco::CsvTable table({"index", "feasible", "rule", "step", "node", "prev_node", "excess", "violations", "cost",
                         "reference", "abs_diff"});
    int64_t feasible = 0;
    double sum_cost = 0, sum_ref = 0, max_diff = 0;
    RuleCounts refused;
    for (const auto& r : records) {
      const double diff = std::abs(r.cost - r.reference);
      feasible += r.feasible;
      if (!r.feasible) refused.add(r.rule, r.excess);
      sum_cost += r.cost;
      sum_ref += r.reference;
      max_diff = std::max(max_diff, diff);
      if (!quiet) {
        std::cout << "instance " << offset + r.index << ": ";
        if (r.feasible) {
          std::cout << "feasible";
        } else if (r.rule == "incomplete") {
          std::cout << "infeasible: incomplete (not every customer served, or no final return)";
        } else {
          std::cout << "infeasible at step " << r.step << " (node " << r.node << " after " << r.prev_node << "): " << r.rule;
          if (r.excess > 0) std::cout << ", exceeded by " << nco::format_double(r.excess);
          if (r.violations > 1) std::cout << " (" << r.violations << " infeasible moves)";
        }
        std::cout << "; cost " << fixed(r.cost) << ", reference " << fixed(r.reference) << "\n";
      }
      table.add_row({std::to_string(offset + r.index), r.feasible ? "1" : "0", r.rule, std::to_string(r.step), std::to_string(r.node),
                     std::to_string(r.prev_node), nco::format_double(r.excess), std::to_string(r.violations),
                     nco::format_double(r.cost), nco::format_double(r.reference), nco::format_double(diff)});
    }
    if (!csv.empty()) table.write(csv);
    const auto n = static_cast<double>(records.size());
    char diff_text[32];
    std::snprintf(diff_text, sizeof diff_text, "%.3g", max_diff);
    if (by_rule) std::cout << refused.table();
    std::cout << "checked " << records.size() << ": " << feasible << " feasible, " << (records.size() - feasible)
              << " infeasible, mean cost " << fixed(sum_cost / n) << ", mean reference " << fixed(sum_ref / n)
              << ", max abs diff " << diff_text << refused.summary() << "\n";
    return 0;
  });
}
