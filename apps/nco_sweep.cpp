// nco-sweep: ablation sweeps from config files. One sweep file in (base configs, axes, stages),
// every point an ordinary run directory, the paper's table out — with the spread over seeds and
// a paired bootstrap comparison with a baseline row. Restartable: finished points are skipped,
// half-done ones resume exactly, failed ones run again.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fnmatch.h>
#include <iostream>
#include <thread>

#include <unistd.h>

#include "apps/app_common.h"
#include "core/error.h"
#include "core/strings.h"
#include "problem/env_config.h"
#include "runtime/progress.h"
#include "config/run_config.h"
#include "config/suites.h"
#include "sweep/analysis_report.h"
#include "sweep/local_runner.h"
#include "sweep/point_runner.h"
#include "sweep/point_state.h"
#include "sweep/report.h"
#include "sweep/slurm.h"
#include "sweep/sweep_file.h"
#include "runtime/thread_layout.h"

namespace {

namespace fs = std::filesystem;
using nco::ConfigError;
using nco::sweep::PointStatus;

// Exit code of a sweep in which some point failed (the others ran).
constexpr int kExitPointsFailed = 1;

std::string self_executable() {
  std::error_code ec;
  const auto p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw nco::Error("cannot find the nco-sweep executable (/proc/self/exe): " + ec.message());
  return p.string();
}

std::string thousands(int64_t n) {
  std::string s = std::to_string(n);
  for (int i = static_cast<int>(s.size()) - 3; i > 0; i -= 3) s.insert(static_cast<std::size_t>(i), ",");
  return s;
}

// The work of one point, in the units a person plans with.
struct Work {
  int64_t train_instances = 0, train_steps = 0, eval_datasets = 0, eval_instances = 0;
  std::string text;
};

Work estimate(const nco::sweep::Sweep& sweep, const nco::sweep::SweepPoint& p) {
  Work w;
  std::vector<std::string> parts;
  const nco::Config& c = p.config;
  if (sweep.train) {
    const int64_t epochs = c.get_int("train.epochs"), per_epoch = c.get_int("train.instances_per_epoch");
    const int64_t batch = c.get_int("train.batch_size");
    w.train_instances = epochs * per_epoch;
    w.train_steps = epochs * ((per_epoch + batch - 1) / batch);
    parts.push_back("train " + thousands(w.train_instances) + " instances (" + thousands(w.train_steps) + " steps of " +
                    std::to_string(batch) + ", N=" + std::to_string(c.get_int("env.size")) + ")");
  }
  if (sweep.eval.enabled) {
    w.eval_datasets = static_cast<int64_t>(sweep.eval.data.size());
    if (!c.is_null("eval.suite")) {
      const auto trained = nco::read_env_config(c).variants;
      for (const auto& d : nco::train::suite_datasets(c.get_string("eval.suite"), c.get_string("data.root"))) {
        const bool seen = d.variant && std::find(trained.begin(), trained.end(), *d.variant) != trained.end();
        if (!sweep.eval.seen_only || seen) ++w.eval_datasets;
      }
    }
    const int64_t num = c.get_int("eval.num");
    w.eval_instances = num > 0 ? w.eval_datasets * num : -1;
    parts.push_back("eval " + std::to_string(w.eval_datasets) + " datasets x " + (num > 0 ? std::to_string(num) : std::string("all")) +
                    " instances x" + std::to_string(c.get_int("eval.aug")));
  }
  w.text = nco::join(parts, "; ");
  return w;
}

std::string settings_text(const nco::sweep::SweepPoint& p) {
  std::vector<std::string> s;
  for (const auto& a : p.assignments) s.push_back(a.key + "=" + a.yaml);
  return nco::join(s, " ");
}

void print_plan(const nco::sweep::Sweep& sweep, const std::vector<const nco::sweep::SweepPoint*>& selected,
                const std::vector<nco::sweep::PointState>& states) {
  std::printf("sweep %s (%s): %zu points in %s; stages: %s%s%s\n", sweep.name.c_str(), sweep.file.c_str(), sweep.points.size(),
              sweep.dir.c_str(), sweep.train ? "train" : "", sweep.eval.enabled ? (sweep.train ? ", eval" : "eval") : "",
              sweep.analyze.enabled ? ", analyze" : "");
  Work total;
  std::size_t to_run = 0;
  for (const auto* p : selected) {
    const auto& state = states[static_cast<std::size_t>(p->index)];
    const Work w = estimate(sweep, *p);
    std::printf("%4lld  %-28s %-8s %s\n      %s\n", static_cast<long long>(p->index), p->name.c_str(),
                nco::sweep::status_name(state.status).c_str(), settings_text(*p).c_str(), w.text.c_str());
    if (state.status == PointStatus::Changed) std::printf("      changed: %s\n", nco::join(state.changes, "; ").c_str());
    if (state.status == PointStatus::Failed) std::printf("      failed: %s\n", state.error.c_str());
    if (state.status == PointStatus::Done) {
      if (nco::sweep::analysis_pending(sweep, *p)) {
        ++to_run;
        std::printf("      analysis stage to run\n");
      }
      continue;
    }
    ++to_run;
    total.train_instances += w.train_instances;
    total.train_steps += w.train_steps;
    total.eval_datasets += w.eval_datasets;
    if (total.eval_instances >= 0) total.eval_instances = w.eval_instances < 0 ? -1 : total.eval_instances + w.eval_instances;
  }
  std::printf("to run: %zu of %zu selected points", to_run, selected.size());
  if (sweep.train) std::printf("; train %s instances (%s steps)", thousands(total.train_instances).c_str(), thousands(total.train_steps).c_str());
  if (sweep.eval.enabled) {
    std::printf("; eval %s datasets, %s instances", thousands(total.eval_datasets).c_str(),
                total.eval_instances < 0 ? "all" : thousands(total.eval_instances).c_str());
  }
  std::printf("\n");
}

// gaps.png, drawn by the optional plotting helper beside the binary's source tree (Python with
// matplotlib); a sweep without it still has every table.
void draw_plot(const nco::sweep::Sweep& sweep) {
  const fs::path exe = self_executable();
  std::string script;
  for (const auto& candidate : {exe.parent_path() / "../scripts/plot_sweep.py", exe.parent_path() / "../share/nco/plot_sweep.py"}) {
    if (fs::exists(candidate)) script = fs::canonical(candidate).string();
  }
  if (script.empty() || ::access("/usr/bin/python3", X_OK) != 0) {
    spdlog::info("gaps.png not drawn (needs python3 and scripts/plot_sweep.py); the tables are complete without it");
    return;
  }
  const std::string table = sweep.dir + "/table.csv", png = sweep.dir + "/gaps.png";
  const std::string cmd = "/usr/bin/python3 " + nco::sweep::shell_quote(script) + " " + nco::sweep::shell_quote(table) + " --png " +
                          nco::sweep::shell_quote(png) + " --title " + nco::sweep::shell_quote(sweep.name) + " 2>&1";
  if (std::system(cmd.c_str()) != 0) spdlog::warn("gaps.png not drawn: {} failed (is python3-matplotlib installed?)", script);
}

int report(const nco::sweep::Sweep& sweep) {
  const auto outcome = nco::sweep::write_report(sweep);
  draw_plot(sweep);
  std::cout << outcome.markdown;
  std::printf("report: %s (%lld done, %lld failed, %lld not finished)\n", nco::join(outcome.files, ", ").c_str(),
              static_cast<long long>(outcome.done), static_cast<long long>(outcome.failed), static_cast<long long>(outcome.pending));
  return outcome.failed > 0 ? kExitPointsFailed : 0;
}

struct Args {
  std::string file, point;
  std::vector<std::string> only, overrides, emit;
  bool dry_run = false, report_only = false, force = false;
  int jobs = 1, threads = 0;
};

void add_options(CLI::App& cli, Args& a) {
  cli.add_option("--config", a.file, "the sweep file (configs/sweeps/*.yaml)")->required()->type_name("FILE");
  cli.add_flag_callback(
      "--list-keys",
      [] {
        // What a sweep file's base, set and axes may name: the run configuration and the point keys.
        std::cout << nco::list_keys(nco::run_config_schema()) << nco::list_keys(nco::sweep::point_schema());
        throw CLI::Success();
      },
      "print every key a sweep file may set (run configuration and point.*) with its type, default and help, and exit");
  cli.add_flag("--dry-run", a.dry_run, "list every point with its settings, state and estimated work; run nothing");
  cli.add_option("--only", a.only, "run only the points whose name matches this glob (repeatable)")->type_name("GLOB")
      ->allow_extra_args(false);
  cli.add_option("--jobs", a.jobs, "points run at once, as separate processes; the cores are split between them")
      ->default_val(1)->check(CLI::Range(1, 256));
  cli.add_option("--threads", a.threads, "cores of each point: its shards or evaluation tasks run on this many single-threaded workers (default: the cores divided by --jobs)")
      ->check(CLI::Range(0, 1024));
  cli.add_flag("--report", a.report_only, "only gather the points' results into the report (e.g. after a cluster ran them)");
  cli.add_flag("--force", a.force, "discard the results of points whose configuration changed since they ran, and rerun them");
  cli.add_option("--point", a.point, "run one point in this process, as a job-array task does: its index (0..n-1) "
                                     "if K is a number, else its name")
      ->type_name("K");
  cli.add_option("--emit", a.emit, "'--emit slurm DIR': write a Slurm job-array script (one task per point), a report job "
                                   "and DIR/submit.sh; run nothing")->expected(2)->type_name("slurm DIR");
  cli.add_option("overrides", a.overrides, "key=value for every point (dotted config keys, values as YAML), e.g. data.root=data")
      ->type_name("KEY=VALUE");
}

int emit_slurm(const Args& a, const nco::sweep::Sweep& sweep) {
  if (a.emit[0] != "slurm") throw ConfigError("--emit: unknown scheduler '" + a.emit[0] + "' (known: slurm)");
  const std::string cwd = fs::current_path().string();
  std::vector<std::string> args{"--config", fs::absolute(a.file).lexically_normal().string()};
  args.insert(args.end(), a.overrides.begin(), a.overrides.end());
  if (a.force) args.push_back("--force");
  const auto scripts = nco::sweep::write_slurm_scripts(sweep, a.emit[1], self_executable(), args, cwd);
  std::printf("wrote %s (array of %zu tasks), %s and %s\nsubmit with: %s\n", scripts.array.c_str(), sweep.points.size(),
              scripts.report.c_str(), scripts.submit.c_str(), scripts.submit.c_str());
  return 0;
}

/// The points --only selects; an --only that matches none is an error.
std::vector<const nco::sweep::SweepPoint*> selected_points(const Args& a, const nco::sweep::Sweep& sweep) {
  std::vector<const nco::sweep::SweepPoint*> selected;
  for (const auto& p : sweep.points) {
    bool match = a.only.empty();
    for (const auto& g : a.only) match = match || ::fnmatch(g.c_str(), p.name.c_str(), 0) == 0;
    if (match) selected.push_back(&p);
  }
  if (selected.empty()) throw ConfigError("--only " + nco::join(a.only, " ") + ": matches no point of " + a.file);
  return selected;
}

/// Runs the selected points that are not done (or whose analysis is), --jobs at a time as
/// processes of this executable, then writes the report.
int run_locally(const Args& a, const nco::sweep::Sweep& sweep, const std::vector<const nco::sweep::SweepPoint*>& selected,
                const std::vector<nco::sweep::PointState>& states) {
  std::vector<std::string> changed;
  std::vector<const nco::sweep::SweepPoint*> pending;
  for (const auto* p : selected) {
    const auto& state = states[static_cast<std::size_t>(p->index)];
    if (state.status == PointStatus::Changed) changed.push_back(p->name + " (" + nco::join(state.changes, "; ") + ")");
    if (state.status != PointStatus::Done || nco::sweep::analysis_pending(sweep, *p)) pending.push_back(p);
  }
  if (!changed.empty() && !a.force) {
    throw ConfigError(a.file + ": " + std::to_string(changed.size()) + " point(s) ran with another configuration: " +
                      nco::join(changed, ", ") + "; run with --force to discard their results, or restore the sweep file");
  }
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  nco::sweep::LocalRunOptions options;
  options.executable = self_executable();
  options.point_args = {"--config", a.file};
  options.point_args.insert(options.point_args.end(), a.overrides.begin(), a.overrides.end());
  if (a.force) options.point_args.push_back("--force");
  options.jobs = a.jobs;
  options.threads_per_job = a.threads > 0 ? a.threads : std::max(1, cores / a.jobs);
  spdlog::info("sweep {}: {} of {} points to run, {} at a time with {} thread(s) each; logs in each point's point.log",
               sweep.name, pending.size(), selected.size(), a.jobs, options.threads_per_job);
  const auto outcome = nco::sweep::run_points_locally(pending, options);
  const int report_code = report(sweep);
  if (outcome.stop_signal) return 128 + outcome.stop_signal;
  return outcome.failed > 0 ? kExitPointsFailed : report_code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"nco-sweep: ablation sweeps from a sweep file: every combination of its axes is a point (an ordinary run "
               "directory: nco-train --resume and nco-eval work on it), trained and/or evaluated, then gathered into the "
               "paper's table (results.csv, table.md, table.csv, comparison.csv, gaps.png in the sweep directory).\n"
               "  nco-sweep --config configs/sweeps/cpu/mtpomo.yaml --dry-run\n"
               "  nco-sweep --config configs/sweeps/cpu/mtpomo.yaml --jobs 2 data.root=data\n"
               "  nco-sweep --config configs/sweeps/paper_mtl_carm.yaml --emit slurm slurm/   # then slurm/submit.sh\n"
               "Re-running skips finished points, resumes half-done ones and re-runs failed ones; a point whose "
               "configuration changed since it ran is refused unless --force. Exit codes: 0 all done, 1 some point "
               "failed, 2 usage or sweep-file error, 3 data error, 130/143 interrupted."};
  Args a;
  add_options(cli, a);
  return nco::app::run(cli, argc, argv, [&]() -> int {
    const nco::sweep::Sweep sweep = nco::sweep::load_sweep(a.file, a.overrides);
    if (!a.point.empty()) {
      nco::train::use_single_threaded_kernels();
      return nco::sweep::run_point(sweep, sweep.find_point(a.point), {a.threads, a.force});
    }
    if (!a.emit.empty()) return emit_slurm(a, sweep);
    if (a.report_only) return report(sweep);
    const auto selected = selected_points(a, sweep);
    std::vector<nco::sweep::PointState> states;
    for (const auto& p : sweep.points) {
      states.push_back(nco::sweep::inspect_point(p.dir, p.fingerprint_text(sweep.eval, sweep.train), sweep.train, sweep.eval.enabled));
    }
    if (a.dry_run) {
      print_plan(sweep, selected, states);
      return 0;
    }
    return run_locally(a, sweep, selected, states);
  });
}
