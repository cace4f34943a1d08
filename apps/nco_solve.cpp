// nco-solve: solves every instance of a dataset file with the native classical solver
// (src/solver: HGS where capacity is the only constraint, SISR elsewhere) and writes the solutions as a reference file of that dataset family, so
// nco-eval --reference and nco-check read it unchanged. Every tour is replayed through the
// environment before anything is written; its cost there is the cost written.
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "apps/app_common.h"
#include "core/atomic_file.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/json_line.h"
#include "core/strings.h"
#include "problem/benchmark_files.h"
#include "envs/checker.h"
#include "problem/dataset.h"
#include "envs/env.h"
#include "io/vrplib.h"
#include "problem/instance_files.h"
#include "solver/solve_set.h"
#include "config/gaps.h"
#include "runtime/progress.h"
#include "eval/solver_replay.h"

namespace {

std::vector<std::vector<int>> as_int_tours(const nco::SolutionSet& set) {
  std::vector<std::vector<int>> out;
  for (const auto& t : set.tours) out.emplace_back(t.begin(), t.end());
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"nco-solve: solve VRP instances with nco's classical solver (a hybrid genetic search with SWAP*\n"
               "where capacity is the only constraint; string removals and greedy re-insertion under simulated\n"
               "annealing for every other variant; both judged by the env's own rules) and write reference\n"
               "solutions. Each instance gets seed = --seed + its index in the file, so the result is the same\n"
               "for any --jobs and any --offset/--num slice. With --iterations and no --time-limit a run is\n"
               "deterministic; a time limit makes it depend on the machine's speed (the metadata says so)."};
  std::string data, protocol, variant, out, initial, reference, csv;
  int64_t offset = 0, num = -1, iterations = 0;
  double time_limit = 0.0;
  int jobs = 1;
  uint64_t seed = 1;
  nco::solver::SearchOptions search;
  std::string method = "auto";
  std::string method_help = "search method:";
  for (const auto& m : nco::solver::method_registry()) method_help += std::string("\n  ") + m.name + ": " + m.summary;
  cli.add_option("--data", data, "instance file (" + nco::instance_formats() + ")")->required();
  cli.add_option("--protocol", protocol, "mvmoe or routefinder; default: .pkl -> mvmoe, .npz -> routefinder");
  cli.add_option("--variant", variant, "variant of a .pkl file; default: from its name (e.g. vrptw50_uniform.pkl)");
  cli.add_option("--offset", offset, "first instance to solve")->default_val(0);
  cli.add_option("--num", num, "number of instances; default: all from the offset");
  cli.add_option("--time-limit", time_limit, "seconds per instance (0: none; then --iterations is needed)")->default_val(0.0);
  cli.add_option("--method", method, method_help)->default_val("auto")->check(CLI::IsMember(nco::solver::method_names()));
  cli.add_option("--iterations", iterations,
                 "iterations per instance: SISR's ruin-and-recreate steps or HGS's offspring (0: none; then "
                 "--time-limit is needed)")
      ->default_val(0);
  cli.add_option("--jobs", jobs, "instances solved in parallel, one thread each")->default_val(1)->check(CLI::PositiveNumber);
  cli.add_option("--seed", seed, "base seed")->default_val(1);
  cli.add_option("--out", out, "solution file to write: .pkl ([(cost, tour)], MVMoE), .npz (actions, costs; RL4CO) or, "
                               "for a .vrp, .sol (CVRPLib, costs in file units with every edge rounded); metadata goes "
                               "beside it in OUT.meta.json")
      ->required();
  cli.add_option("--initial", initial, "start from these solutions (a reference file of the same instances, e.g. a "
                                       "model's tours); the result is never worse than them");
  cli.add_option("--reference", reference, "compare with these solutions (a .sol for a .vrp): gap per instance in --csv, "
                                           "mean gap printed");
  cli.add_option("--csv", csv, "per-instance results (index, cost, seconds, iterations, routes, reference, gap_pct)");
  cli.add_option("--removed", search.mean_removed, "mean customers removed per iteration (SISR's c-bar)")->default_val(10.0);
  cli.add_option("--max-string", search.max_string, "longest removed string (SISR's L-max)")->default_val(10);
  cli.add_option("--blink-rate", search.blink_rate, "probability of skipping an insertion position")->default_val(0.01);
  cli.add_option("--start-temperature", search.start_temperature,
                 "annealing start temperature, as a fraction of the mean pairwise distance")
      ->default_val(0.2);
  cli.add_option("--end-temperature", search.end_temperature, "annealing end temperature, likewise")->default_val(0.002);

  return nco::app::run(cli, argc, argv, [&] {
    nco::app::configure_threads(1);  // torch only replays the tours; the search is torch-free
    nco::InstanceFileOptions load;
    if (!protocol.empty()) load.protocol = nco::parse_protocol(protocol);
    if (!variant.empty()) load.variant = nco::Variant::parse(variant);
    load.reference = reference;
    load.offset = offset;
    load.num = num;
    // CVRPLib .vrp files hold one instance whose costs round every edge; their solutions are .sol files.
    const bool vrplib = nco::ends_with(data, ".vrp");
    if (vrplib != nco::ends_with(out, ".sol")) {
      throw nco::ConfigError("--out " + out + ": a .vrp instance is written as a .sol solution, other data as .pkl or .npz");
    }
    if (!vrplib) nco::format_of(out);  // a bad extension fails before the work, not after
    nco::InstanceFile file = nco::read_instance_file(data, load);
    const nco::InstanceSet set = std::move(file.instances);
    const double cost_scale = file.cost_scale, cost_rounding_scale = file.cost_rounding_scale;
    const std::optional<nco::SolutionSet> refs = std::move(file.references);
    const nco::Instance instances = nco::Instance::from_set(set);
    nco::check_servable(instances);

    nco::solver::SetSearch how;
    how.options = search;
    how.options.method = nco::solver::parse_method(method);
    how.options.iterations = iterations;
    how.options.time_limit = time_limit;
    how.options.seed = seed;
    how.jobs = jobs;
    how.first_index = offset;
    how.cost_rounding_scale = cost_rounding_scale;
    std::vector<std::vector<int>> starts;
    if (!initial.empty()) starts = as_int_tours(nco::load_solutions(initial, offset, set.num));

    const auto begin = std::chrono::steady_clock::now();
    double cost_sum = 0.0;
    auto last_report = begin;
    how.on_solved = [&](int64_t done, int64_t, const nco::solver::SearchResult& r) {
      cost_sum += r.best.cost * cost_scale;
      const auto now = std::chrono::steady_clock::now();
      if (done < set.num && std::chrono::duration<double>(now - last_report).count() < 2.0) return;
      last_report = now;
      const double elapsed = std::chrono::duration<double>(now - begin).count();
      const double eta = elapsed / static_cast<double>(done) * static_cast<double>(set.num - done);
      std::fprintf(stderr, "nco-solve: %lld/%lld solved, mean cost %.6f, %s elapsed, ETA %s\n", static_cast<long long>(done),
                   static_cast<long long>(set.num), cost_sum / static_cast<double>(done),
                   nco::train::format_duration(elapsed).c_str(), nco::train::format_duration(eta).c_str());
    };
    const auto results = nco::solver::solve_set(set, how, starts);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();

    // The env is the judge of record: every tour must replay feasible there.
    auto replay = nco::train::replay_solver_results(instances, set, results, cost_rounding_scale);
    nco::SolutionSet& solutions = replay.solutions;
    solutions.source = out;
    if (const auto& r = replay.failure) {
      // Kept for the bug report under a name no reader mistakes for references.
      const std::string rejected = out + ".rejected" + (vrplib ? std::string(".pkl") : out.substr(out.rfind('.')));
      nco::save_solutions(rejected, solutions);
      throw nco::Error(data + ": instance " + std::to_string(offset + r->index) + ": the solver's tour fails the env's " +
                       r->rule + " rule at step " + std::to_string(r->step) + " (node " + std::to_string(r->node) +
                       "); this is a bug of the solver's judge: " + out + " was not written, the tours are in " + rejected);
    }
    for (double& cost : solutions.costs) {
      // In the file's units. Where every edge is rounded the exact sum lies on the rounding grid,
      // which the env's float32 sum misses by a few ulps: snap it back.
      if (cost_rounding_scale > 0) cost = std::round(cost * cost_rounding_scale) / cost_rounding_scale;
      cost *= cost_scale;
    }

    std::vector<nco::train::InstanceScore> scores;
    bool stopped_by_time = false;
    double seconds = 0.0;
    int64_t total_iterations = 0;
    std::vector<std::string> methods_used;
    nco::CsvTable table({"index", "cost", "seconds", "iterations", "routes", "reference", "gap_pct"});
    for (int64_t i = 0; i < set.num; ++i) {
      const auto& r = results[static_cast<std::size_t>(i)];
      stopped_by_time |= r.stopped_by_time;
      seconds += r.seconds;
      total_iterations += r.iterations;
      const std::string used = nco::solver::method_name(r.method);
      if (std::find(methods_used.begin(), methods_used.end(), used) == methods_used.end()) methods_used.push_back(used);
      nco::train::InstanceScore score;
      score.index = offset + i;
      score.obj = score.obj_noaug = solutions.costs[static_cast<std::size_t>(i)];
      if (refs) score.ref = nco::train::usable_reference(refs->costs[static_cast<std::size_t>(i)]);
      scores.push_back(score);
      table.add_row({std::to_string(score.index), nco::format_double(score.obj), nco::format_double(r.seconds),
                     std::to_string(r.iterations), std::to_string(r.best.routes.size()),
                     score.ref ? nco::format_double(*score.ref) : "",
                     score.ref ? nco::format_double(nco::train::gap_pct(score.obj, *score.ref)) : ""});
    }
    const auto summary = nco::train::summarize(scores);

    if (vrplib) {
      nco::io::VrplibSolution sol;
      sol.cost = solutions.costs.front();
      std::vector<int64_t> route;
      for (const int64_t node : solutions.tours.front()) {
        if (node == 0) {
          sol.routes.push_back(route);
          route.clear();
        } else {
          route.push_back(node);
        }
      }
      if (!route.empty()) sol.routes.push_back(route);
      nco::write_file_atomic(out, nco::io::write_vrplib_solution(sol));
    } else {
      nco::save_solutions(out, solutions);
    }
    nco::JsonLine meta;
    meta.add("solver", "nco-solve")
        .add("method", method)
        .add("methods_used", nco::join(methods_used, ","))
        .add("data", data)
        .add("protocol", nco::protocol_name(set.protocol))
        .add("offset", offset)
        .add("num", set.num)
        .add("seed", static_cast<double>(seed))
        .add("iterations", iterations)
        .add("time_limit_s", time_limit)
        .add("stopped_by_time_limit", stopped_by_time)
        .add("deterministic", time_limit <= 0)
        .add("initial", initial)
        .add("mean_cost", summary.obj)
        .add("mean_seconds_per_instance", seconds / static_cast<double>(set.num))
        .add("mean_iterations_per_instance", static_cast<double>(total_iterations) / static_cast<double>(set.num))
        .add("jobs", jobs)
        .add("wall_seconds", wall)
        .add("checked_by_env", true);
    nco::write_file_atomic(out + ".meta.json", meta.str() + "\n");
    if (!csv.empty()) table.write(csv);

    char line[256];
    std::snprintf(line, sizeof line, "solved %lld: mean cost %.6f, %.2f s and %.0f iterations per instance, all feasible in the env",
                  static_cast<long long>(set.num), summary.obj, seconds / static_cast<double>(set.num),
                  static_cast<double>(total_iterations) / static_cast<double>(set.num));
    std::cout << line;
    if (summary.gap_pct) {
      std::snprintf(line, sizeof line, "; mean reference %.6f, mean gap %.4f %%", *summary.ref_obj, *summary.gap_pct);
      std::cout << line;
    }
    std::cout << "\nwrote " << out << " and " << out << ".meta.json\n";
    return 0;
  });
}
