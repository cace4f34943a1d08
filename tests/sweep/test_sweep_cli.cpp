// nco-sweep as a user runs it: a tiny real sweep (2 strategies x 2 seeds, a few training steps,
// eval on 2 bundled slices x 4 instances) and what the report says about it, restarts (nothing
// redone; SIGKILL mid-point), failures, changed configurations, --dry-run and --emit slurm.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <map>
#include <thread>

#include "core/atomic_file.h"
#include "core/csv.h"
#include "core/strings.h"
#include "support/cli.h"
#include "support/temp_dir.h"
#include "core/stats.h"

using namespace nco;
using namespace nco::test;

namespace {

namespace fs = std::filesystem;

const std::string kData = std::string(NCO_TEST_DATA_DIR) + "/mvmoe/";

// The tiny sweep; `dir` is relative to where it runs, so two copies give identical results.csv.
std::string tiny_sweep(const std::string& extra_set = "", const std::string& axes = "  - model.strategy: [pre, carm]\n  - seed: [1, 2]\n",
                       const std::string& point_name = "{model.strategy}-s{seed}") {
  return "name: tiny\n"
         "dir: out\n"
         "base: " + std::string(NCO_SOURCE_DIR) + "/configs/cpu/smoke.yaml\n"
         "set:\n"
         "  env.size: 10\n"
         "  train: {epochs: 2, instances_per_epoch: 32, batch_size: 16, validate_every: 0, checkpoint_every_steps: 1, log_every: 1}\n" +
         extra_set +
         "axes:\n" + axes +
         "point_name: '" + point_name + "'\n"
         "stages:\n"
         "  train: true\n"
         "  eval:\n"
         "    data: [" + kData + "CVRP/cvrp50_uniform.pkl, " + kData + "VRPTW/vrptw50_uniform.pkl]\n"
         "    reference: [" + kData + "CVRP/hgs_cvrp50_uniform.pkl, " + kData + "VRPTW/hgs_vrptw50_uniform.pkl]\n"
         "    num: 4\n"
         "report: {row: '{model.strategy}', baseline: pre, bootstrap_resamples: 200}\n";
}

Result sweep_in(const TempDir& dir, const std::string& args) {
  return run("cd " + dir.path() + " && " + bin("nco-sweep") + " --config sweep.yaml --threads 1 " + args);
}

std::string fixed2(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

double gap_of(const std::string& gaps_csv, const std::string& dataset) {
  const CsvTable t = read_csv(gaps_csv);
  for (std::size_t r = 0; r < t.rows(); ++r) {
    if (t.row(r)[t.column("dataset")] == dataset) return *parse_double(t.row(r)[t.column("gap_pct")]);
  }
  FAIL("no row " << dataset << " in " << gaps_csv);
  return 0;
}

fs::file_time_type mtime(const std::string& p) { return fs::last_write_time(p); }

}  // namespace

TEST_CASE("nco-sweep --help explains every option") {
  const Result r = run(bin("nco-sweep") + " --help");
  CHECK(r.code == 0);
  for (const char* opt : {"--config", "--dry-run", "--only", "--jobs", "--threads", "--report", "--force", "--point", "--emit",
                          "KEY=VALUE"}) {
    CHECK(r.output.find(opt) != std::string::npos);
  }
}

TEST_CASE("nco-sweep: a tiny sweep gives the right results.csv and table, and a second run does no work, and a changed one is refused") {
  TempDir dir;
  dir.write("sweep.yaml", tiny_sweep());
  const Result first = sweep_in(dir, "--jobs 2");
  INFO(first.output);
  REQUIRE(first.code == 0);
  const std::vector<std::string> points{"pre-s1", "pre-s2", "carm-s1", "carm-s2"};
  const std::vector<std::string> datasets{"cvrp50_uniform", "vrptw50_uniform"};

  // results.csv: one row per point x dataset, axis columns, nco-eval's summary columns.
  const CsvTable results = read_csv(dir.file("out/results.csv"));
  REQUIRE(results.rows() == 8);
  CHECK(join(std::vector<std::string>(results.header().begin(), results.header().begin() + 5), ",") ==
        "point,status,model.strategy,seed,backbone");
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::size_t d = 0; d < datasets.size(); ++d) {
      const auto& row = results.row(2 * i + d);
      CHECK(row[0] == points[i]);
      CHECK(row[1] == "done");
      CHECK(row[results.column("dataset")] == datasets[d]);
      CHECK(row[results.column("instances")] == "4");
      CHECK(*parse_double(row[results.column("gap_pct")]) == gap_of(dir.file("out/" + points[i] + "/gaps.csv"), datasets[d]));
    }
  }

  // table.md: the mean ± std over the two seeds, recomputed from the points' own gaps.csv.
  const std::string md = slurp(dir.file("out/table.md"));
  INFO(md);
  CHECK(md.find("| Configuration | Params | cvrp50_uniform* | vrptw50_uniform* | Avg seen | Best |") != std::string::npos);
  std::map<std::string, std::vector<double>> avg;
  for (const std::string row : {"pre", "carm"}) {
    std::string expected = "| " + row + " | ";
    std::vector<double> per_seed_avg;
    for (const std::string seed : {"1", "2"}) {
      const std::string g = dir.file("out/" + row + "-s" + seed + "/gaps.csv");
      per_seed_avg.push_back((gap_of(g, datasets[0]) + gap_of(g, datasets[1])) / 2);
    }
    for (const auto& d : datasets) {
      const std::vector<double> v{gap_of(dir.file("out/" + row + "-s1/gaps.csv"), d), gap_of(dir.file("out/" + row + "-s2/gaps.csv"), d)};
      const std::string cell = fixed2(nco::mean(v)) + " ± " + fixed2(nco::sample_std(v));
      CHECK(md.find(cell) != std::string::npos);
    }
    CHECK(md.find(fixed2(nco::mean(per_seed_avg)) + " ± " + fixed2(nco::sample_std(per_seed_avg))) != std::string::npos);
  }
  CHECK(md.find("## Paired comparison with `pre`") != std::string::npos);
  CHECK(fs::exists(dir.file("out/table.csv")));
  CHECK(fs::exists(dir.file("out/comparison.csv")));
  if (python_has("matplotlib")) CHECK(fs::file_size(dir.file("out/gaps.png")) > 1000);
  // Each point is an ordinary run directory.
  CHECK(fs::exists(dir.file("out/pre-s1/config.resolved.yaml")));
  CHECK(fs::exists(dir.file("out/pre-s1/metrics.csv")));
  CHECK(slurp(dir.file("out/pre-s1/config.resolved.yaml")).find("dir: out/pre-s1") != std::string::npos);

  // Again: nothing to run, nothing rewritten but the report.
  const auto gaps_time = mtime(dir.file("out/carm-s2/gaps.csv"));
  const auto log_size = fs::file_size(dir.file("out/carm-s2/point.log"));
  const Result second = sweep_in(dir, "--jobs 2");
  INFO(second.output);
  CHECK(second.code == 0);
  CHECK(second.output.find("0 of 4 points to run") != std::string::npos);
  CHECK(mtime(dir.file("out/carm-s2/gaps.csv")) == gaps_time);
  CHECK(fs::file_size(dir.file("out/carm-s2/point.log")) == log_size);
  CHECK(slurp(dir.file("out/results.csv")) == results.to_string());

  // --dry-run lists every point, its settings, state and work.
  const Result plan = sweep_in(dir, "--dry-run");
  CHECK(plan.code == 0);
  CHECK(plan.output.find("carm-s2") != std::string::npos);
  CHECK(plan.output.find("model.strategy=carm seed=2") != std::string::npos);
  CHECK(plan.output.find("train 64 instances (4 steps of 16, N=10); eval 2 datasets x 4 instances x8") != std::string::npos);
  CHECK(plan.output.find("to run: 0 of 4 selected points") != std::string::npos);

  // The same sweep with another learning rate: every finished point is stale; refused, by key.
  const Result changed = sweep_in(dir, "train.lr=0.01");
  check_error(changed, 2, "4 point(s) ran with another configuration: pre-s1 (train.lr: 0.001 -> 0.01)");
  const Result forced = sweep_in(dir, "--only 'pre-s*' --force train.lr=0.01");
  INFO(forced.output);
  CHECK(forced.code == 0);
  CHECK(forced.output.find("2 of 2 points to run") != std::string::npos);
  CHECK(slurp(dir.file("out/pre-s1/config.resolved.yaml")).find("lr: 0.01") != std::string::npos);
  CHECK(mtime(dir.file("out/carm-s2/gaps.csv")) == gaps_time);  // not selected: untouched
}

TEST_CASE("nco-sweep: a sweep directory reduced to what is committed (no checkpoints, no models) reports the same bytes, and a rerun from another data.root does no work") {
  TempDir dir, committed;
  dir.write("sweep.yaml", tiny_sweep());
  const Result first = sweep_in(dir, "--jobs 2");
  INFO(first.output);
  REQUIRE(first.code == 0);
  // The per-instance rows are kept compressed once a point's evaluation is done.
  CHECK_FALSE(fs::exists(dir.file("out/pre-s1/instances.csv")));
  REQUIRE(fs::exists(dir.file("out/pre-s1/instances.csv.gz")));
  const Result rows = run("gzip -dc " + dir.file("out/pre-s1/instances.csv.gz") + " | head -1");
  CHECK(rows.output.rfind("dataset,index,obj,ref_obj,gap_pct", 0) == 0);

  // What a commit of the results keeps: every point's small files, no checkpoint, no model.
  committed.write("sweep.yaml", tiny_sweep());
  for (const auto& entry : fs::recursive_directory_iterator(dir.file("out"))) {
    const std::string rel = fs::relative(entry.path(), dir.path()).string();
    const std::string name = entry.path().filename().string();
    if (rel.find("/checkpoints") != std::string::npos || name == "model.pt" || name == ".lock") continue;
    if (entry.is_directory()) fs::create_directories(committed.file(rel));
    else fs::copy_file(entry.path(), committed.file(rel));
  }
  for (const char* report : {"results.csv", "table.md", "table.csv", "comparison.csv"}) fs::remove(committed.file(std::string("out/") + report));
  const Result report = sweep_in(committed, "--report");
  INFO(report.output);
  REQUIRE(report.code == 0);
  for (const char* file : {"results.csv", "table.md", "table.csv", "comparison.csv"}) {
    INFO(file);
    CHECK(slurp(committed.file(std::string("out/") + file)) == slurp(dir.file(std::string("out/") + file)));
  }
  CHECK(report.output.find("4 done") != std::string::npos);

  // A finished point is finished without its model file, wherever the data now lie.
  const Result rerun = sweep_in(committed, "data.root=/some/other/checkout/data");
  INFO(rerun.output);
  CHECK(rerun.code == 0);
  CHECK(rerun.output.find("0 of 4 points to run") != std::string::npos);
  CHECK_FALSE(fs::exists(committed.file("out/pre-s1/model.pt")));
}

TEST_CASE("nco-sweep: killed with SIGKILL mid-point, a re-run ends with the results of an uninterrupted sweep") {
  // Longer training, so the kill lands inside point 0.
  const std::string set = "  train.epochs: 4\n  train.instances_per_epoch: 96\n";
  TempDir whole, killed;
  whole.write("sweep.yaml", tiny_sweep(set));
  killed.write("sweep.yaml", tiny_sweep(set));
  const Result reference = sweep_in(whole, "");
  INFO(reference.output);
  REQUIRE(reference.code == 0);

  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    if (::chdir(killed.path().c_str()) != 0) ::_exit(127);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, STDOUT_FILENO);
    ::dup2(null, STDERR_FILENO);
    const std::string exe = bin("nco-sweep");
    ::execl(exe.c_str(), exe.c_str(), "--config", "sweep.yaml", "--threads", "1", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const std::string first_checkpoint = killed.file("out/pre-s1/checkpoints/last.pt");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(first_checkpoint) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  REQUIRE(fs::exists(first_checkpoint));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  CHECK(WIFSIGNALED(status));
  CHECK_FALSE(fs::exists(killed.file("out/pre-s1/point.yaml")));  // it was mid-point

  const Result rerun = sweep_in(killed, "");  // waits for the orphaned point process, then resumes
  INFO(rerun.output);
  REQUIRE(rerun.code == 0);
  CHECK(slurp(killed.file("out/results.csv")) == slurp(whole.file("out/results.csv")));
  for (const std::string p : {"pre-s1", "pre-s2", "carm-s1", "carm-s2"}) {
    CHECK(slurp(killed.file("out/" + p + "/weights.sha256")) == slurp(whole.file("out/" + p + "/weights.sha256")));
  }
  CHECK(slurp(killed.file("out/pre-s1/log.txt")).find("resumed") != std::string::npos);
  // Its record counts the training's seconds over both sittings, as the trainer's clock (carried
  // by the checkpoint) logged them last, not the second sitting's alone.
  const CsvTable metrics = read_csv(killed.file("out/pre-s1/metrics.csv"));
  const auto logged = parse_double(metrics.row(metrics.rows() - 1)[metrics.column("elapsed_s")]);
  std::smatch recorded;
  const std::string record = slurp(killed.file("out/pre-s1/point.yaml"));
  REQUIRE(std::regex_search(record, recorded, std::regex("train_seconds: ([0-9.e+-]+)")));
  REQUIRE(logged);
  CHECK(parse_double(recorded[1].str()) == *logged);
}

TEST_CASE("nco-sweep: a failing point does not stop the others, and the report marks it, the exit code is 1, a re-run retries it") {
  TempDir dir;
  // An offset past the end of the 20-instance slices fails that point's eval stage.
  dir.write("sweep.yaml", tiny_sweep("", "  - model.strategy: [pre]\n  - seed: [1]\n  - eval.offset: [0, 500]\n", "o{eval.offset}"));
  const Result r = sweep_in(dir, "--jobs 2");
  INFO(r.output);
  CHECK(r.code == 1);
  CHECK(fs::exists(dir.file("out/o0/gaps.csv")));
  const std::string record = slurp(dir.file("out/o500/point.yaml"));
  CHECK(record.find("status: failed") != std::string::npos);
  CHECK(record.find("offset") != std::string::npos);
  const std::string md = slurp(dir.file("out/table.md"));
  CHECK(md.find("1 done, 1 failed") != std::string::npos);
  CHECK(md.find("Failed points:") != std::string::npos);
  const CsvTable results = read_csv(dir.file("out/results.csv"));
  CHECK(results.row(results.rows() - 1)[1] == "failed");
  const Result again = sweep_in(dir, "");
  CHECK(again.code == 1);
  CHECK(again.output.find("1 of 2 points to run") != std::string::npos);
  CHECK(slurp(dir.file("out/o500/point.log")).find("trained already") != std::string::npos);  // only the failed stage ran again
}

TEST_CASE("nco-sweep: a point with train.nproc=2 trains with 2 nco-train workers, to the weights of train.shards=2") {
  TempDir dir;
  // Two points that must end with the same weights: one data-parallel, one sharded in-process.
  dir.write("sweep.yaml", tiny_sweep("", "  - train.nproc: [1, 2]\n", "p{train.nproc}"));
  const std::string sweep = slurp(dir.file("sweep.yaml"));
  const std::string sharded = std::regex_replace(sweep, std::regex("log_every: 1\\}"), "log_every: 1, shards: 2}");
  dir.write("sweep.yaml", std::regex_replace(sharded, std::regex("report: .*"), "report: {row: 'p{train.nproc}', baseline: p1}"));
  const Result r = sweep_in(dir, "--jobs 1");
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK(slurp(dir.file("out/p2/point.log")).find("p2: training with 2 worker processes") != std::string::npos);
  const std::string one = slurp(dir.file("out/p1/weights.sha256")), two = slurp(dir.file("out/p2/weights.sha256"));
  CHECK(!one.empty());
  CHECK(one == two);
  CHECK(slurp(dir.file("out/p1/gaps.csv")).substr(0, 40) == slurp(dir.file("out/p2/gaps.csv")).substr(0, 40));
}

TEST_CASE("nco-sweep --emit slurm: a job array whose tasks run the points, and a report job") {
  TempDir dir;
  dir.write("sweep.yaml", tiny_sweep());
  const Result emit = sweep_in(dir, "--emit slurm slurm");
  INFO(emit.output);
  REQUIRE(emit.code == 0);
  const std::string array = slurp(dir.file("slurm/tiny.sbatch"));
  INFO(array);
  CHECK(array.find("#SBATCH --array=0-3\n") != std::string::npos);
  CHECK(array.find("#SBATCH --cpus-per-task=2\n") != std::string::npos);
  CHECK(array.find("--point \"$SLURM_ARRAY_TASK_ID\"") != std::string::npos);
  CHECK(slurp(dir.file("slurm/submit.sh")).find("--dependency=afterany:") != std::string::npos);
  CHECK(fs::is_directory(dir.file("out/slurm")));
  // Run the array's tasks as Slurm would (the #SBATCH lines are comments to bash), then the report.
  for (int k = 3; k >= 0; --k) {
    const Result task = run("SLURM_ARRAY_TASK_ID=" + std::to_string(k) + " SLURM_CPUS_PER_TASK=1 bash " + dir.file("slurm/tiny.sbatch"));
    INFO(task.output);
    CHECK(task.code == 0);
  }
  const Result report = run("bash " + dir.file("slurm/tiny-report.sbatch"));
  INFO(report.output);
  CHECK(report.code == 0);
  TempDir local;
  local.write("sweep.yaml", tiny_sweep());
  REQUIRE(sweep_in(local, "--jobs 2").code == 0);
  CHECK(slurp(dir.file("out/results.csv")) == slurp(local.file("out/results.csv")));
}

TEST_CASE("nco-sweep: bad sweep files and arguments give one line naming the file and key") {
  TempDir dir;
  dir.write("sweep.yaml", tiny_sweep("", "  - model.stratgy: [pre]\n"));
  check_error(sweep_in(dir, ""), 2, "sweep.yaml:8: axis: unknown key 'model.stratgy' (did you mean 'model.strategy'?)");
  dir.write("sweep.yaml", tiny_sweep());
  check_error(sweep_in(dir, "--only 'x*'"), 2, "--only x*: matches no point");
  check_error(sweep_in(dir, "--point 9"), 2, "no point '9' (points 0-3");
  check_error(sweep_in(dir, "--emit pbs d"), 2, "unknown scheduler 'pbs'");
}

TEST_CASE("nco-sweep: an eval-only sweep of an official checkpoint gives nco-eval's numbers") {
  TempDir dir;
  const std::string golden = std::string(NCO_TEST_DATA_DIR) + "/../golden/mtpomo/weights.pt";
  const std::string cvrp = kData + "CVRP/cvrp50_uniform.pkl", ref = kData + "CVRP/hgs_cvrp50_uniform.pkl";
  dir.write("sweep.yaml", "name: official\ndir: out\nbase: " + std::string(NCO_SOURCE_DIR) + "/configs/base/mvmoe_protocol.yaml\n"
                          "set: {point: {checkpoint: " + golden + ", from: official, backbone: mtpomo}}\n"
                          "axes:\n  - eval.aug: [1, 8]\n"
                          "stages:\n  train: false\n  eval: {data: [" + cvrp + "], reference: [" + ref + "], num: 4}\n");
  const Result r = sweep_in(dir, "");
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK_FALSE(fs::exists(dir.file("out/8/model.pt")));  // nothing trained
  const Result direct = run(bin("nco-eval") + " --from official --backbone mtpomo --checkpoint " + golden + " --data " + cvrp +
                            " --reference " + ref + " --num 4 --aug 8 --threads 1 --out " + dir.file("direct.csv"));
  INFO(direct.output);
  REQUIRE(direct.code == 0);
  CHECK(gap_of(dir.file("out/8/gaps.csv"), "cvrp50_uniform") == gap_of(dir.file("direct.csv"), "cvrp50_uniform"));
  CHECK(gap_of(dir.file("out/1/gaps.csv"), "cvrp50_uniform") > gap_of(dir.file("out/8/gaps.csv"), "cvrp50_uniform") - 1e-9);
  CHECK(slurp(dir.file("out/table.md")).find("| 463.1K |") != std::string::npos);  // parameters of the golden MTPOMO
}

TEST_CASE("nco-sweep: the analysis stage gives nco-analyze's numbers per point, their tables, and reruns alone when its settings change") {
  TempDir dir;
  const std::string golden = std::string(NCO_TEST_DATA_DIR) + "/../golden/mtpomo/weights.pt";
  const std::string cvrp = kData + "CVRP/cvrp50_uniform.pkl", cvrp_ref = kData + "CVRP/hgs_cvrp50_uniform.pkl";
  const std::string tw = kData + "VRPTW/vrptw50_uniform.pkl", tw_ref = kData + "VRPTW/hgs_vrptw50_uniform.pkl";
  const auto sweep_file = [&](int num) {
    return "name: analysed\ndir: out\nbase: " + std::string(NCO_SOURCE_DIR) + "/configs/base/mvmoe_protocol.yaml\n"
           "set: {point: {checkpoint: " + golden + ", from: official, backbone: mtpomo}}\n"
           "axes:\n  - eval.aug: [1, 8]\n"
           "stages:\n  train: false\n  eval: {data: [" + cvrp + "], reference: [" + cvrp_ref + "], num: 2}\n"
           "  analyze: {data: [" + cvrp + ", " + tw + "], reference: [" + cvrp_ref + ", " + tw_ref + "], num: " + std::to_string(num) + "}\n";
  };
  dir.write("sweep.yaml", sweep_file(3));
  const Result r = sweep_in(dir, "");
  INFO(r.output);
  REQUIRE(r.code == 0);
  const std::string analysis = dir.file("out/8/analysis/");
  CHECK(fs::exists(analysis + "cvrp50_uniform/heatmap.png"));
  const CsvTable summary = read_csv(analysis + "similarity_summary.csv");
  REQUIRE(summary.rows() == 2);
  CHECK(summary.row(0)[summary.column("instances")] == "3");
  const CsvTable masks = read_csv(analysis + "masks.csv");
  REQUIRE(masks.rows() == 4);  // reference and model tours, per dataset
  CHECK(masks.row(0)[masks.column("tours")] == "reference");

  // The point's numbers are nco-analyze's on the same model and data.
  const Result direct = run(bin("nco-analyze") + " similarity --from official --backbone mtpomo --checkpoint " + golden + " --data " + cvrp +
                            " --data " + tw + " --num 3 --no-heatmap --threads 1 --out " + dir.file("direct"));
  INFO(direct.output);
  REQUIRE(direct.code == 0);
  const CsvTable own = read_csv(dir.file("direct/similarity_summary.csv"));
  REQUIRE(own.rows() == 2);
  for (const char* column : {"unvisited_mean", "chosen_mean", "chosen_rank_fraction_mean", "hidden_std"}) {
    CHECK(own.row(1)[own.column(column)] == summary.row(1)[summary.column(column)]);
  }

  // The sweep's tables: a row per point and dataset, and the hidden shares beside the references'.
  const std::string md = slurp(dir.file("out/similarity.md"));
  INFO(md);
  CHECK(md.find("| S unvisited | S chosen | rank fraction | S feasible | S hidden |") != std::string::npos);
  CHECK(md.find("| 8 | vrptw50_uniform |") != std::string::npos);
  const std::string masks_md = slurp(dir.file("out/masks.md"));
  INFO(masks_md);
  CHECK(masks_md.find("| dataset | reference | 1 | 8 |") != std::string::npos);
  CHECK(masks_md.find("| vrptw50_uniform | ") != std::string::npos);

  // Nothing to do again; other analysis settings rerun the analysis alone.
  const Result again = sweep_in(dir, "");
  CHECK(again.output.find("0 of 2 points to run") != std::string::npos);
  const auto gaps_time = mtime(dir.file("out/8/gaps.csv"));
  dir.write("sweep.yaml", sweep_file(2));
  const Result changed = sweep_in(dir, "");
  INFO(changed.output);
  REQUIRE(changed.code == 0);
  CHECK(changed.output.find("2 of 2 points to run") != std::string::npos);
  CHECK(mtime(dir.file("out/8/gaps.csv")) == gaps_time);
  CHECK(read_csv(analysis + "similarity_summary.csv").row(0)[summary.column("instances")] == "2");
}
