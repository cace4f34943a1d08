// nco-solve: solves every instance of a dataset file with the native classical solver
// (src/solver: HGS wherever it serves the variant, SISR elsewhere) and writes the solutions as a
// reference file of that dataset family, so nco-eval --reference and nco-check read it unchanged.
// Every tour is replayed through the environment before anything is written; its cost there is the
// cost written.
#include <torch/types.h>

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

struct Args {
  std::string data, protocol, variant, out, initial, reference, csv;
  int64_t offset = 0, num = -1, iterations = 0;
  double time_limit = 0.0;
  int jobs = 1;
  uint64_t seed = 1;
  nco::solver::SearchOptions search;
  std::string method = "auto";
  std::string clock = "wall";
  /// CVRPLib .vrp files hold one instance whose costs round every edge; their solutions are .sol files.
  bool vrplib() const { return nco::ends_with(data, ".vrp"); }
};

void add_options(CLI::App& cli, Args& a) {
  const std::string method_help = nco::solver::method_help("search method:");
  cli.add_option("--data", a.data, "instance file (" + nco::instance_formats() + ")")->required();
  cli.add_option("--protocol", a.protocol, "mvmoe or routefinder; default: .pkl -> mvmoe, .npz -> routefinder");
  cli.add_option("--variant", a.variant, "variant of a .pkl file; default: from its name (e.g. vrptw50_uniform.pkl)");
  cli.add_option("--offset", a.offset, "first instance to solve")->default_val(0);
  cli.add_option("--num", a.num, "number of instances; default: all from the offset");
  cli.add_option("--time-limit", a.time_limit, "seconds per instance, on --clock (0: none; then --iterations is needed)")->default_val(0.0);
  std::string clock_help = "what --time-limit counts:";
  for (const auto& c : nco::solver::budget_clock_registry().entries()) clock_help += "\n  " + c.name + ": " + c.summary;
  cli.add_option("--clock", a.clock, clock_help)->default_val("wall")->check(CLI::IsMember(nco::solver::budget_clock_names()));
  cli.add_option("--method", a.method, method_help)->default_val("auto")->check(CLI::IsMember(nco::solver::method_names()));
  cli.add_option("--iterations", a.iterations,
                 "iterations per instance: SISR's ruin-and-recreate steps or HGS's offspring (0: none; then "
                 "--time-limit is needed)")
      ->default_val(0);
  cli.add_option("--jobs", a.jobs, "instances solved in parallel, one thread each")->default_val(1)->check(CLI::PositiveNumber);
  cli.add_option("--seed", a.seed, "base seed")->default_val(1);
  cli.add_option("--out", a.out, "solution file to write: .pkl ([(cost, tour)], MVMoE), .npz (actions, costs; RL4CO) or, "
                                 "for a .vrp, .sol (CVRPLib, costs in file units with every edge rounded); metadata goes "
                                 "beside it in OUT.meta.json")
      ->required();
  cli.add_option("--initial", a.initial, "start from these solutions (a reference file of the same instances, e.g. a "
                                         "model's tours); the result is never worse than them");
  cli.add_option("--reference", a.reference, "compare with these solutions (a .sol for a .vrp): gap per instance in --csv, "
                                             "mean gap printed");
  cli.add_option("--csv", a.csv, "per-instance results (index, cost, seconds, iterations, routes, reference, gap_pct)");
  cli.add_option("--removed", a.search.mean_removed, "mean customers removed per iteration (SISR's c-bar)")->default_val(10.0);
  cli.add_option("--max-string", a.search.max_string, "longest removed string (SISR's L-max)")->default_val(10);
  cli.add_option("--blink-rate", a.search.blink_rate, "probability of skipping an insertion position")->default_val(0.01);
  cli.add_option("--split-rate", a.search.split_rate,
                 "probability that a removed string is a split string, which keeps a middle block in place")
      ->default_val(a.search.split_rate);
  cli.add_option("--split-keep", a.search.split_keep,
                 "probability of keeping one more customer in a split string's middle block")
      ->default_val(a.search.split_keep);
  cli.add_option("--start-temperature", a.search.start_temperature,
                 "annealing start temperature, as a fraction of the mean pairwise distance")
      ->default_val(0.2);
  cli.add_option("--end-temperature", a.search.end_temperature, "annealing end temperature, likewise")->default_val(0.002);
  cli.add_option("--restart-after", a.search.restart_after,
                 "HGS: offspring in a row without a new best before the population restarts from fresh random giant "
                 "tours, the best so far kept (Vidal's default)")
      ->default_val(a.search.restart_after)
      ->check(CLI::PositiveNumber);
}

/// The instances to solve, their references and the solver's starting tours.
struct Input {
  nco::InstanceFile file;
  nco::Instance instances;
  std::vector<std::vector<int>> starts;
};

Input load_input(const Args& a) {
  nco::InstanceFileOptions load;
  if (!a.protocol.empty()) load.protocol = nco::parse_protocol(a.protocol);
  if (!a.variant.empty()) load.variant = nco::Variant::parse(a.variant);
  load.reference = a.reference;
  load.offset = a.offset;
  load.num = a.num;
  if (a.vrplib() != nco::ends_with(a.out, ".sol")) {
    throw nco::ConfigError("--out " + a.out + ": a .vrp instance is written as a .sol solution, other data as .pkl or .npz");
  }
  if (!a.vrplib()) nco::format_of(a.out);  // a bad extension fails before the work, not after
  Input in;
  in.file = nco::read_instance_file(a.data, load);
  in.instances = nco::Instance::from_set(in.file.instances);
  nco::check_servable(in.instances);
  if (!a.initial.empty()) in.starts = as_int_tours(nco::load_solutions(a.initial, a.offset, in.file.instances.num));
  return in;
}

/// Solves every instance on --jobs threads, with a progress line every 2 s.
std::vector<nco::solver::SearchResult> solve(const Args& a, const Input& in) {
  nco::solver::SetSearch how;
  how.options = a.search;
  how.options.method = nco::solver::parse_method(a.method);
  how.options.iterations = a.iterations;
  how.options.time_limit = a.time_limit;
  how.options.clock = nco::solver::parse_budget_clock(a.clock);
  how.options.seed = a.seed;
  how.jobs = a.jobs;
  how.first_index = a.offset;
  how.cost_rounding_scale = in.file.cost_rounding_scale;
  const int64_t total = in.file.instances.num;
  const auto begin = std::chrono::steady_clock::now();
  double cost_sum = 0.0;
  auto last_report = begin;
  how.on_solved = [&](int64_t done, int64_t, const nco::solver::SearchResult& r) {
    cost_sum += r.best.cost * in.file.cost_scale;
    const auto now = std::chrono::steady_clock::now();
    if (done < total && std::chrono::duration<double>(now - last_report).count() < 2.0) return;
    last_report = now;
    const double elapsed = std::chrono::duration<double>(now - begin).count();
    const double eta = elapsed / static_cast<double>(done) * static_cast<double>(total - done);
    std::fprintf(stderr, "nco-solve: %lld/%lld solved, mean cost %.6f, %s elapsed, ETA %s\n", static_cast<long long>(done),
                 static_cast<long long>(total), cost_sum / static_cast<double>(done),
                 nco::train::format_duration(elapsed).c_str(), nco::train::format_duration(eta).c_str());
  };
  return nco::solver::solve_set(in.file.instances, how, in.starts);
}

/// The env is the judge of record: every tour must replay feasible there, and its cost there, in
/// the file's units, is the cost written. A refused tour is a bug of the solver's judge: the tours
/// are kept for the bug report under a name no reader mistakes for references, and nothing else.
nco::SolutionSet judged_solutions(const Args& a, const Input& in, const std::vector<nco::solver::SearchResult>& results) {
  const double rounding = in.file.cost_rounding_scale;
  auto replay = nco::train::replay_solver_results(in.instances, in.file.instances, results, rounding);
  nco::SolutionSet solutions = std::move(replay.solutions);
  solutions.source = a.out;
  if (const auto& r = replay.failure) {
    const std::string rejected = a.out + ".rejected" + (a.vrplib() ? std::string(".pkl") : a.out.substr(a.out.rfind('.')));
    nco::save_solutions(rejected, solutions);
    throw nco::Error(a.data + ": instance " + std::to_string(a.offset + r->index) + ": the solver's tour fails the env's " +
                     r->rule + " rule at step " + std::to_string(r->step) + " (node " + std::to_string(r->node) +
                     "); this is a bug of the solver's judge: " + a.out + " was not written, the tours are in " + rejected);
  }
  for (double& cost : solutions.costs) {
    // Where every edge is rounded the exact sum lies on the rounding grid, which the env's float32
    // sum misses by a few ulps: snap it back.
    if (rounding > 0) cost = std::round(cost * rounding) / rounding;
    cost *= in.file.cost_scale;
  }
  return solutions;
}

/// Per instance and in all: costs, gaps to the references, time and iterations spent.
struct Tally {
  std::vector<nco::train::InstanceScore> scores;
  nco::CsvTable table{{"index", "cost", "seconds", "iterations", "routes", "reference", "gap_pct"}};
  bool stopped_by_time = false;
  double seconds = 0.0;
  int64_t iterations = 0;
  int64_t restarts = 0;
  std::vector<std::string> methods_used;
};

Tally tally(const Args& a, const Input& in, const std::vector<nco::solver::SearchResult>& results,
            const nco::SolutionSet& solutions) {
  Tally t;
  const auto& refs = in.file.references;
  for (int64_t i = 0; i < in.file.instances.num; ++i) {
    const auto& r = results[static_cast<std::size_t>(i)];
    t.stopped_by_time |= r.stopped_by_time;
    t.seconds += r.seconds;
    t.iterations += r.iterations;
    t.restarts += r.restarts;
    const std::string used = nco::solver::method_name(r.method);
    if (std::find(t.methods_used.begin(), t.methods_used.end(), used) == t.methods_used.end()) t.methods_used.push_back(used);
    nco::train::InstanceScore score;
    score.index = a.offset + i;
    score.obj = score.obj_noaug = solutions.costs[static_cast<std::size_t>(i)];
    if (refs) score.ref = nco::train::usable_reference(refs->costs[static_cast<std::size_t>(i)]);
    t.scores.push_back(score);
    t.table.add_row({std::to_string(score.index), nco::format_double(score.obj), nco::format_double(r.seconds),
                     std::to_string(r.iterations), std::to_string(r.best.routes.size()),
                     score.ref ? nco::format_double(*score.ref) : "",
                     score.ref ? nco::format_double(nco::train::gap_pct(score.obj, *score.ref)) : ""});
  }
  return t;
}

/// A .vrp's solution as a CVRPLib .sol; every other as a reference file of its dataset family.
void write_solutions(const Args& a, const nco::SolutionSet& solutions) {
  if (!a.vrplib()) return nco::save_solutions(a.out, solutions);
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
  nco::write_file_atomic(a.out, nco::io::write_vrplib_solution(sol));
}

void write_metadata(const Args& a, const Input& in, const Tally& t, double mean_cost, double wall) {
  const auto n = static_cast<double>(in.file.instances.num);
  nco::JsonLine meta;
  meta.add("solver", "nco-solve")
      .add("method", a.method)
      .add("methods_used", nco::join(t.methods_used, ","))
      .add("data", a.data)
      .add("protocol", nco::protocol_name(in.file.instances.protocol))
      .add("offset", a.offset)
      .add("num", in.file.instances.num)
      .add("seed", static_cast<double>(a.seed))
      .add("iterations", a.iterations)
      .add("time_limit_s", a.time_limit)
      .add("time_limit_clock", a.clock)
      .add("stopped_by_time_limit", t.stopped_by_time)
      .add("deterministic", a.time_limit <= 0)
      .add("initial", a.initial)
      .add("restart_after", a.search.restart_after)
      .add("mean_cost", mean_cost)
      .add("mean_seconds_per_instance", t.seconds / n)
      .add("mean_iterations_per_instance", static_cast<double>(t.iterations) / n)
      .add("mean_restarts_per_instance", static_cast<double>(t.restarts) / n)
      .add("jobs", a.jobs)
      .add("wall_seconds", wall)
      .add("checked_by_env", true);
  nco::write_file_atomic(a.out + ".meta.json", meta.str() + "\n");
}

void print_summary(const Args& a, const Tally& t, const nco::train::GapSummary& summary, int64_t num) {
  char line[256];
  std::snprintf(line, sizeof line, "solved %lld: mean cost %.6f, %.2f s and %.0f iterations per instance, all feasible in the env",
                static_cast<long long>(num), summary.obj, t.seconds / static_cast<double>(num),
                static_cast<double>(t.iterations) / static_cast<double>(num));
  std::cout << line;
  if (summary.gap_pct) {
    std::snprintf(line, sizeof line, "; mean reference %.6f, mean gap %.4f %%", *summary.ref_obj, *summary.gap_pct);
    std::cout << line;
  }
  std::cout << "\nwrote " << a.out << " and " << a.out << ".meta.json\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"nco-solve: solve VRP instances with nco's classical solver (by default a hybrid genetic search\n"
               "with SWAP* wherever it serves the variant: every one under RouteFinder's rules, MVMoE's without\n"
               "backhauls; string removals and greedy re-insertion under simulated annealing for the rest; both\n"
               "judged by the env's own rules; see --method) and write reference solutions. Each instance gets\n"
               "seed = --seed + its index in the file, so the result is the same for any --jobs and any\n"
               "--offset/--num slice. With --iterations and no --time-limit a run is deterministic; a time\n"
               "limit makes it depend on the machine's speed (the metadata says so)."};
  Args a;
  add_options(cli, a);
  return nco::app::run(cli, argc, argv, [&] {
    nco::app::configure_threads(1);  // torch only replays the tours; the search is torch-free
    const Input in = load_input(a);
    const auto begin = std::chrono::steady_clock::now();
    const auto results = solve(a, in);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    const nco::SolutionSet solutions = judged_solutions(a, in, results);
    const Tally t = tally(a, in, results, solutions);
    const auto summary = nco::train::summarize(t.scores);
    write_solutions(a, solutions);
    write_metadata(a, in, t, summary.obj, wall);
    if (!a.csv.empty()) t.table.write(a.csv);
    print_summary(a, t, summary, in.file.instances.num);
    return 0;
  });
}
