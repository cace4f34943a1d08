// nco-sweep's torch-free half: the statistics, sweep files (expansion and every error), point
// states and the report, on point directories the tests write themselves.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>

#include "core/atomic_file.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/strings.h"
#include "support/temp_dir.h"
#include "sweep/point_state.h"
#include "sweep/report.h"
#include "core/stats.h"
#include "sweep/sweep_file.h"

using namespace nco;
using namespace nco::sweep;
using nco::test::TempDir;

namespace {

const std::string kSmoke = std::string(NCO_SOURCE_DIR) + "/configs/cpu/smoke.yaml";

// A sweep file in `dir` with the given body after a base line.
std::string sweep_file(const TempDir& dir, const std::string& body, const std::string& name = "s.yaml") {
  return dir.write(name, "base: " + kSmoke + "\n" + body);
}

std::string error_of(const std::string& file, const std::vector<std::string>& overrides = {}) {
  try {
    load_sweep(file, overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("mean, sample std and quantiles") {
  CHECK(mean({1, 2, 3, 4}) == 2.5);
  CHECK(sample_std({2, 4, 4, 4, 5, 5, 7, 9}) == Approx(2.138089935).epsilon(1e-9));
  CHECK(sample_std({3}) == 0.0);
  CHECK(quantile({4, 1, 3, 2}, 0.0) == 1.0);
  CHECK(quantile({4, 1, 3, 2}, 1.0) == 4.0);
  CHECK(quantile({4, 1, 3, 2}, 0.5) == 2.5);  // numpy's default (linear) interpolation
  CHECK(quantile({1, 2, 3, 4, 5}, 0.25) == 2.0);
}

TEST_CASE("paired bootstrap: identical rows give an interval of exactly zero") {
  PairedStrata data;
  data.differences = {std::vector<double>(50, 0.0), std::vector<double>(30, 0.0)};
  const auto ci = paired_bootstrap(data, 500, 7);
  CHECK(ci.estimate == 0.0);
  CHECK(ci.low == 0.0);
  CHECK(ci.high == 0.0);
}

TEST_CASE("paired bootstrap: a constant shift gives exactly that shift") {
  for (double shift : {0.25, -1.5, 0.1}) {
    PairedStrata data;
    data.differences = {std::vector<double>(40, shift), std::vector<double>(17, shift)};
    const auto ci = paired_bootstrap(data, 300, 1);
    CHECK(ci.estimate == Approx(shift).margin(1e-12));
    CHECK(ci.low == ci.estimate);  // every resample averages the same values in the same way
    CHECK(ci.high == ci.estimate);
  }
}

TEST_CASE("paired bootstrap: noisy differences give the normal-theory interval, deterministically in the seed") {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.5, 2.0);
  PairedStrata data;
  data.differences.resize(1);
  for (int i = 0; i < 2000; ++i) data.differences[0].push_back(noise(rng));
  const auto ci = paired_bootstrap(data, 4000, 11);
  const double m = mean(data.differences[0]);
  const double se = sample_std(data.differences[0]) / std::sqrt(2000.0);
  CHECK(ci.estimate == m);
  CHECK(ci.low < m);
  CHECK(ci.high > m);
  // The percentile interval of a mean of 2000 draws is the normal one to within a few percent.
  CHECK((ci.high - ci.low) == Approx(2 * 1.959964 * se).epsilon(0.08));
  CHECK((m - ci.low) == Approx(ci.high - m).epsilon(0.15));
  const auto again = paired_bootstrap(data, 4000, 11);
  CHECK(again.low == ci.low);
  CHECK(again.high == ci.high);
  CHECK(paired_bootstrap(data, 4000, 12).low != ci.low);
}

TEST_CASE("paired bootstrap: the statistic averages strata equally, empty strata are ignored") {
  PairedStrata data;
  data.differences = {std::vector<double>(10, 1.0), std::vector<double>(1000, 3.0), {}};
  CHECK(paired_bootstrap(data, 10, 0).estimate == 2.0);  // (1 + 3) / 2, not weighted by size
  CHECK_THROWS_AS(paired_bootstrap(PairedStrata{{{}, {}}}, 10, 0), std::invalid_argument);
}

TEST_CASE("a sweep expands to the cross product of its axes, first axis slowest, with zip groups") {
  TempDir dir;
  const std::string file = sweep_file(dir,
                                      "name: grid\ndir: " + dir.file("out") + "\n"
                                      "axes:\n"
                                      "  - model.strategy: [pre, fge, carm]\n"
                                      "  - zip: {seed: [1, 2], train.lr: [0.001, 0.0005]}\n"
                                      "point_name: '{model.strategy}-s{seed}'\n"
                                      "stages: {train: true}\n");
  const Sweep sw = load_sweep(file);
  REQUIRE(sw.points.size() == 6);
  std::vector<std::string> names;
  for (const auto& p : sw.points) names.push_back(p.name);
  CHECK(names == std::vector<std::string>{"pre-s1", "pre-s2", "fge-s1", "fge-s2", "carm-s1", "carm-s2"});
  const SweepPoint& p = sw.points[3];
  CHECK(p.config.get_string("model.strategy") == "fge");
  CHECK(p.config.get_int("seed") == 2);
  CHECK(p.config.get_float("train.lr") == 0.0005);
  CHECK(p.config.get_string("run.dir") == dir.file("out") + "/fge-s2");
  CHECK(p.dir == dir.file("out") + "/fge-s2");
  // The seed axis makes replicates: rows are the strategies.
  CHECK(sw.report.replicate_key == "seed");
  CHECK(sw.rows() == std::vector<std::string>{"pre", "fge", "carm"});
  CHECK(p.row == "fge");
  CHECK(p.replicate == "2");
  // Unset keys keep the base file's values; an override applies to every point.
  CHECK(p.config.get_int("env.size") == 10);
  const Sweep with = load_sweep(file, {"env.size=12"});
  for (const auto& q : with.points) CHECK(q.config.get_int("env.size") == 12);
  CHECK(&sw.find_point("fge-s2") != &sw.find_point("4"));
  CHECK(sw.find_point("4").name == "carm-s1");
  // A number is always an index, even where a point is named like one.
  const Sweep numbered = load_sweep(sweep_file(dir, "axes:\n  - seed: [1, 0]\npoint_name: '{seed}'\nstages: {train: true}\n", "n.yaml"));
  CHECK(numbered.find_point("1").name == "0");
  CHECK(numbered.find_point("0").name == "1");
  CHECK_THROWS_WITH(sw.find_point("fgee-s2"), Catch::Contains("did you mean 'fge-s2'"));
}

TEST_CASE("sweep files: set (nested or dotted), default names and rows, stages.eval keys") {
  TempDir dir;
  const std::string file = sweep_file(dir,
                                      "set:\n  train: {epochs: 2}\n  env.size: 11\n"
                                      "axes:\n  - model.strategy: [pre, carm]\n  - seed: [5, 6]\n"
                                      "stages:\n  train: true\n  eval: {data: [a.pkl], reference: [none], num: 3, aug: 1}\n");
  const Sweep sw = load_sweep(file);
  CHECK(sw.name == "s");
  CHECK(sw.dir == "runs/sweeps/s");
  REQUIRE(sw.points.size() == 4);
  CHECK(sw.points[0].name == "pre-5");
  CHECK(sw.points[0].row == "pre");
  CHECK(sw.points[0].config.get_int("train.epochs") == 2);
  CHECK(sw.points[0].config.get_int("env.size") == 11);
  CHECK(sw.points[0].config.get_int("eval.num") == 3);
  CHECK(sw.points[0].config.get_int("eval.aug") == 1);
  CHECK(sw.eval.enabled);
  CHECK(sw.eval.data == std::vector<std::string>{"a.pkl"});
}

TEST_CASE("sweep files: a test-time search on an axis of an eval-only sweep, one model per point and no training") {
  // The pattern of configs/sweeps/cpu/search_mtpomo.yaml: the methods zip their keys, the models
  // are checkpoints another sweep trained, so a new search value never retrains anything.
  TempDir dir;
  const Sweep sw = load_sweep(sweep_file(dir,
                                         "axes:\n"
                                         "  - zip: {eval.search.method: [none, sgbs, eas-lay], eval.search.iterations: [0, 0, 6]}\n"
                                         "  - zip: {point.checkpoint: [p.pt, c.pt], model.strategy: [pre, carm]}\n"
                                         "point_name: \"{eval.search.method}-{model.strategy}\"\n"
                                         "stages: {train: false, eval: {data: [a.pkl], num: 2}}\n"
                                         "report: {row: \"{eval.search.method}-{model.strategy}\", baseline: none-pre}\n"));
  CHECK_FALSE(sw.train);
  REQUIRE(sw.points.size() == 6);
  CHECK(sw.points[0].name == "none-pre");
  CHECK(sw.points[5].name == "eas-lay-carm");
  CHECK(sw.points[5].config.get_string("eval.search.method") == "eas-lay");
  CHECK(sw.points[5].config.get_int("eval.search.iterations") == 6);
  CHECK(sw.points[5].point.get_string("point.checkpoint") == "c.pt");
  CHECK(sw.rows().size() == 6);
}

TEST_CASE("bad sweep files: one clear error naming the file, line and key") {
  TempDir dir;
  const std::string axes = "stages: {train: true}\naxes:\n";
  SECTION("unknown axis key, with the nearest valid key") {
    const auto f = sweep_file(dir, axes + "  - model.stratgy: [pre]\n");
    const std::string e = error_of(f);
    CHECK_THAT(e, Catch::StartsWith(f + ":4:"));
    CHECK_THAT(e, Catch::Contains("unknown key 'model.stratgy'") && Catch::Contains("did you mean 'model.strategy'"));
  }
  SECTION("an empty axis") {
    const auto f = sweep_file(dir, axes + "  - seed: []\n");
    CHECK_THAT(error_of(f), Catch::StartsWith(f + ":4:") && Catch::Contains("axis 'seed' has no values"));
  }
  SECTION("an axis value of the wrong type") {
    const auto f = sweep_file(dir, axes + "  - seed: [1, two]\n");
    CHECK_THAT(error_of(f), Catch::Contains(f + ":4") && Catch::Contains("key 'seed'") && Catch::Contains("expected an integer"));
  }
  SECTION("two points with the same name") {
    const auto f = sweep_file(dir, axes + "  - model.strategy: [pre, fge]\n  - seed: [1, 2]\npoint_name: 'x-{seed}'\n");
    CHECK_THAT(error_of(f), Catch::StartsWith(f + ":") && Catch::Contains("points 0 and 2 are both named 'x-1'"));
  }
  SECTION("a zip group of unequal lengths") {
    const auto f = sweep_file(dir, axes + "  - zip: {seed: [1, 2, 3], train.lr: [0.1, 0.2]}\n");
    CHECK_THAT(error_of(f), Catch::StartsWith(f + ":4:") && Catch::Contains("'train.lr' has 2 values, 'seed' has 3"));
  }
  SECTION("a baseline that is not a row") {
    const auto f = sweep_file(dir, axes + "  - model.strategy: [pre, fge]\nreport: {baseline: prre}\n");
    CHECK_THAT(error_of(f), Catch::StartsWith(f + ":5:") && Catch::Contains("report.baseline 'prre' is not a row") &&
                                Catch::Contains("did you mean 'pre'"));
  }
  SECTION("a key on two axes") {
    const auto f = sweep_file(dir, axes + "  - seed: [1]\n  - zip: {seed: [2], train.lr: [0.1]}\n");
    CHECK_THAT(error_of(f), Catch::Contains("key 'seed' is on two axes"));
  }
  SECTION("an unknown top-level, set or stages.eval key") {
    CHECK_THAT(error_of(sweep_file(dir, axes + "  - seed: [1]\naxis: []\n")), Catch::Contains("unknown key 'axis'") &&
                                                                                  Catch::Contains("did you mean 'axes'"));
    CHECK_THAT(error_of(sweep_file(dir, axes + "  - seed: [1]\nset: {train: {epoch: 3}}\n")),
               Catch::Contains(":5:") && Catch::Contains("unknown key 'train.epoch'") && Catch::Contains("'train.epochs'"));
    CHECK_THAT(error_of(sweep_file(dir, "stages: {eval: {suite: mvmoe50, nmu: 3}}\nset: {point.checkpoint: m.pt}\n")),
               Catch::Contains("unknown key 'stages.eval.nmu'") && Catch::Contains("did you mean 'num'"));
  }
  SECTION("an override of an axis key") {
    const auto f = sweep_file(dir, axes + "  - seed: [1, 2]\n");
    CHECK_THAT(error_of(f, {"seed=3"}), Catch::Contains("'seed' is an axis") && Catch::Contains("--only"));
  }
  SECTION("an eval-only sweep without a model, and a training sweep with one") {
    CHECK_THAT(error_of(sweep_file(dir, "stages: {train: false, eval: {suite: mvmoe50}}\n")),
               Catch::Contains("needs point.checkpoint"));
    CHECK_THAT(error_of(sweep_file(dir, "stages: {train: true}\nset: {point.checkpoint: m.pt}\n")),
               Catch::Contains("point.checkpoint is for eval-only sweeps"));
    CHECK_THAT(error_of(sweep_file(dir, "stages: {train: false, eval: {suite: mvmoe50}}\nset: {point: {checkpoint: m.pt, from: official}}\n")),
               Catch::Contains("point.from=official needs point.backbone"));
  }
  SECTION("no stages, an eval stage without datasets, unpaired references") {
    CHECK_THAT(error_of(sweep_file(dir, "axes: []\n")), Catch::Contains("no 'stages'"));
    CHECK_THAT(error_of(sweep_file(dir, "stages: {train: true, eval: {num: 3}}\n")), Catch::Contains("names no datasets"));
    CHECK_THAT(error_of(sweep_file(dir, "stages: {train: true, eval: {data: [a, b], reference: [c]}}\n")),
               Catch::Contains("2 data and 1 reference"));
  }
  SECTION("a file that does not exist or is not YAML") {
    CHECK_THAT(error_of(dir.file("missing.yaml")), Catch::Contains("cannot open sweep file"));
    CHECK_THAT(error_of(dir.write("bad.yaml", "axes: [\n")), Catch::Contains("YAML syntax error"));
  }
}

TEST_CASE("fingerprints: non-default settings only, thread counts excluded, changes reported by key") {
  TempDir dir;
  const std::string body = "dir: " + dir.file("out") + "\naxes:\n  - seed: [1]\nstages: {train: true}\n";
  const Sweep a = load_sweep(sweep_file(dir, body));
  const Sweep b = load_sweep(sweep_file(dir, body), {"train.lr=0.5"});
  const Sweep threads = load_sweep(sweep_file(dir, body), {"train.threads=1", "eval.threads=1"});
  const std::string fa = a.points[0].fingerprint_text(a.eval, a.train);
  CHECK(fa.find("model.strategy: carm") != std::string::npos);  // from the base file
  CHECK(fa.find("eval.aug:") == std::string::npos);              // at its default
  CHECK(threads.points[0].fingerprint_text(threads.eval, threads.train) == fa);
  const std::string fb = b.points[0].fingerprint_text(b.eval, b.train);
  CHECK(fingerprint_changes(fa, fb) == std::vector<std::string>{"train.lr: 0.001 -> 0.5"});
  CHECK(fingerprint_changes(fa + "extra.key: 1\n", fa) == std::vector<std::string>{"extra.key: 1 -> (default)"});
}

TEST_CASE("fingerprints: a point at a key's earlier default keeps the fingerprint it had before the default changed") {
  // train.fast_attention became the default on 2026-12-24: points finished before then trained
  // with the official arithmetic and have no line for it.
  TempDir dir;
  const std::string body = "dir: " + dir.file("out") + "\naxes:\n  - seed: [1]\nstages: {train: true}\n";
  const Sweep official = load_sweep(sweep_file(dir, body), {"train.fast_attention=false"});
  const Sweep fused = load_sweep(sweep_file(dir, body), {"train.fast_attention=true"});
  const Sweep unset = load_sweep(sweep_file(dir, body));
  const std::string fo = official.points[0].fingerprint_text(official.eval, official.train);
  const std::string ff = fused.points[0].fingerprint_text(fused.eval, fused.train);
  CHECK(fo.find("train.fast_attention") == std::string::npos);
  CHECK(ff.find("train.fast_attention: true\n") != std::string::npos);
  CHECK(unset.points[0].fingerprint_text(unset.eval, unset.train) == ff);
  CHECK(fingerprint_changes(fo, ff) == std::vector<std::string>{"train.fast_attention: (default) -> true"});
}

TEST_CASE("point states: new, partial, done, failed, changed") {
  TempDir dir;
  const std::string p = dir.file("p");
  const std::string fp = "stages.train: true\nseed: 1\n";
  CHECK(inspect_point(p, fp, true, true).status == PointStatus::New);
  std::filesystem::create_directories(p + "/checkpoints");
  write_file_atomic(point_files::fingerprint(p), fp);
  CHECK(inspect_point(p, fp, true, true).status == PointStatus::Partial);
  write_file_atomic(point_files::model(p), "m");
  write_file_atomic(point_files::gaps(p), "dataset\n");
  PointRecord r;
  r.status = "done";
  r.fingerprint = sha256_hex(fp);
  r.parameters = 42;
  write_point_record(p, r);
  CHECK(inspect_point(p, fp, true, true).status == PointStatus::Done);
  CHECK(read_point_record(p)->parameters == 42);
  std::filesystem::remove(point_files::gaps(p));  // an output lost: not done
  CHECK(inspect_point(p, fp, true, true).status == PointStatus::Partial);
  const auto changed = inspect_point(p, "stages.train: true\nseed: 2\n", true, true);
  CHECK(changed.status == PointStatus::Changed);
  CHECK(changed.changes == std::vector<std::string>{"seed: 1 -> 2"});
  r.status = "failed";
  r.error = "boom";
  write_point_record(p, r);
  const auto failed = inspect_point(p, fp, true, true);
  CHECK(failed.status == PointStatus::Failed);
  CHECK(failed.error == "boom");
  write_file_atomic(point_files::record(p), "status: [\n");
  CHECK_THROWS_WITH(read_point_record(p), Catch::Contains(point_files::record(p)) && Catch::Contains("not a point record"));
  write_file_atomic(point_files::record(p), "status: done\n");
  CHECK_THROWS_WITH(read_point_record(p), Catch::Contains("field 'fingerprint' is missing"));
}

TEST_CASE("CSV files read back as written, with quotes, and bad ones name the record") {
  TempDir dir;
  CsvTable t({"a", "b"});
  t.add_row({"x,y", "say \"hi\"\nthere"});
  t.add_row({"", "2"});
  t.write(dir.file("t.csv"));
  const CsvTable back = read_csv(dir.file("t.csv"));
  CHECK(back.to_string() == t.to_string());
  CHECK(back.row(0)[1] == "say \"hi\"\nthere");
  CHECK(back.column("b") == 1);
  CHECK_THROWS_WITH(back.column("c"), Catch::Contains(dir.file("t.csv")) && Catch::Contains("no column 'c'"));
  CHECK_THROWS_WITH(parse_csv("a,b\n1\n", "f.csv"), Catch::Contains("f.csv: record 1 has 1 fields"));
  CHECK_THROWS_WITH(parse_csv("a\n\"open\n", "f.csv"), Catch::Contains("unterminated"));
}

// ------------------------------------------------------------------------------------- report

namespace {

// An eval-only sweep over two rows x two seeds; the test writes each point's outputs itself.
struct FakeSweep {
  TempDir dir;
  Sweep sweep;
  FakeSweep(const std::string& extra = "report: {baseline: pre, bootstrap_resamples: 500, seen: [CVRP]}\n")
      : sweep(load_sweep(sweep_file(dir, "dir: " + dir.file("out") + "\n"
                                         "axes:\n  - model.strategy: [pre, carm]\n  - seed: [1, 2]\n"
                                         "set: {point.checkpoint: m.pt}\n"
                                         "stages: {train: false, eval: {data: [a.pkl, b.pkl]}}\n" + extra))) {}

  // Writes a finished point: per dataset the per-instance gaps; gaps.csv holds their means (and,
  // where `improved` is given, the gaps after --improve, as nco-eval adds them).
  void finish(std::size_t point, const std::map<std::string, std::vector<double>>& gaps,
              const std::map<std::string, double>& improved = {}) {
    const SweepPoint& p = sweep.points.at(point);
    std::filesystem::create_directories(p.dir);
    const std::string fp = p.fingerprint_text(sweep.eval, sweep.train);
    write_file_atomic(point_files::fingerprint(p.dir), fp);
    std::vector<std::string> header{"backbone", "strategy", "checkpoint", "dataset", "variant", "size", "instances", "augment", "obj",
                                    "ref_obj", "gap_pct", "ref_name", "time_s", "instances_per_s", "obj_noaug", "gap_noaug_pct",
                                    "ref_missing"};
    if (!improved.empty()) header.insert(header.end(), {"obj_improved", "gap_improved_pct"});
    CsvTable summary(header);
    CsvTable instances({"dataset", "index", "obj", "ref_obj", "gap_pct", "obj_noaug", "gap_noaug_pct"});
    for (const auto& [dataset, values] : gaps) {
      const std::string variant = dataset == "A50" ? "CVRP" : "VRPTW";
      std::vector<std::string> row{"mtpomo", p.config.get_string("model.strategy"), "m.pt", dataset, variant, "50",
                                   std::to_string(values.size()), "8", "1", "1", format_double(mean(values)), "hgs", "0.5", "10", "1",
                                   "1", "0"};
      if (!improved.empty()) row.insert(row.end(), {"1", format_double(improved.at(dataset))});
      summary.add_row(row);
      for (std::size_t i = 0; i < values.size(); ++i) {
        instances.add_row({dataset, std::to_string(i), "1", "1", format_double(values[i]), "1", "1"});
      }
    }
    summary.write(point_files::gaps(p.dir));
    instances.write(point_files::instances(p.dir));
    PointRecord r;
    r.status = "done";
    r.fingerprint = sha256_hex(fp);
    r.parameters = 1000 + static_cast<int64_t>(point);
    write_point_record(p.dir, r);
  }
};

std::string fixed2(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

}  // namespace

TEST_CASE("report: results.csv rows, the paper-layout table with mean ± std, and the paired comparison") {
  FakeSweep f;
  // pre seeds 1, 2 and carm seeds 1, 2 on datasets A50 (CVRP, seen) and B50 (VRPTW, unseen).
  f.finish(0, {{"A50", {4, 6}}, {"B50", {10, 12, 14}}});
  f.finish(1, {{"A50", {5, 7}}, {"B50", {11, 13, 15}}});
  f.finish(2, {{"A50", {3, 5}}, {"B50", {10, 12, 17}}});
  f.finish(3, {{"A50", {3, 4}}, {"B50", {9, 11, 17}}});
  const ReportOutcome out = write_report(f.sweep);
  CHECK(out.done == 4);
  CHECK(out.failed == 0);

  const CsvTable results = read_csv(f.sweep.dir + "/results.csv");
  REQUIRE(results.rows() == 8);  // 4 points x 2 datasets
  CHECK(results.header()[0] == "point");
  CHECK(results.header()[2] == "model.strategy");
  CHECK(results.header()[3] == "seed");
  CHECK_FALSE(results.has_column("time_s"));
  CHECK_FALSE(results.has_column("instances_per_s"));
  CHECK(results.row(7)[0] == "carm-2");
  CHECK(results.row(7)[results.column("dataset")] == "B50");
  CHECK(results.row(7)[results.column("gap_pct")] == format_double(37.0 / 3));

  // Per point means: pre A50 {5, 6}, B50 {12, 13}; carm A50 {4, 3.5}, B50 {13, 37/3}.
  const double carm_b2 = 37.0 / 3;
  const double pre_a = mean({5, 6}), pre_b = mean({12, 13}), carm_a = mean({4, 3.5}), carm_b = mean({13, carm_b2});
  const double pre_all = mean({mean({5, 12}), mean({6, 13})}), carm_all = mean({mean({4, 13}), mean({3.5, carm_b2})});
  const std::string md = out.markdown;
  INFO(md);
  CHECK(md.find("| Configuration | Params | A50* | B50 | Avg seen | Avg unseen | Avg all | Best |") != std::string::npos);
  const std::string pre_row = "| pre | 1.0K | " + fixed2(pre_a) + " ± " + fixed2(sample_std({5, 6})) + " | **" + fixed2(pre_b) + " ± " +
                              fixed2(sample_std({12, 13})) + "** | " + fixed2(pre_a) + " ± " + fixed2(sample_std({5, 6})) + " | **" +
                              fixed2(pre_b) + " ± " + fixed2(sample_std({12, 13})) + "** | " + fixed2(pre_all) + " ± " +
                              fixed2(sample_std({8.5, 9.5})) + " | 1/2 |";
  CHECK(md.find(pre_row) != std::string::npos);
  CHECK(md.find("| carm | 1.0K | **" + fixed2(carm_a) + " ± " + fixed2(sample_std({4, 3.5})) + "** | " + fixed2(carm_b)) !=
        std::string::npos);
  CHECK(md.find("| " + fixed2(carm_b) + " ± " + fixed2(sample_std({13, carm_b2})) + " |") != std::string::npos);
  CHECK(md.find("**" + fixed2(carm_all) + " ± " + fixed2(sample_std({8.5, mean({3.5, carm_b2})})) + "** | 1/2 |") != std::string::npos);

  const CsvTable table = read_csv(f.sweep.dir + "/table.csv");
  REQUIRE(table.rows() == 2);
  CHECK(table.row(0)[table.column("row")] == "pre");
  CHECK(*parse_double(table.row(0)[table.column("A50")]) == pre_a);
  CHECK(*parse_double(table.row(1)[table.column("avg_all")]) == Approx(carm_all));
  CHECK(*parse_double(table.row(1)[table.column("avg_all_std")]) == Approx(sample_std({8.5, mean({3.5, carm_b2})})));
  CHECK(table.row(1)[table.column("parameters")] == "1002");

  // Paired: per instance, carm's mean over seeds minus pre's. A50: (3+3)/2-(4+5)/2, (5+4)/2-(6+7)/2
  // = -1.5, -2; B50: (10+9)/2-(10+11)/2, (12+11)/2-(12+13)/2, (17+17)/2-(14+15)/2 = -1, -1, +2.5.
  const CsvTable cmp = read_csv(f.sweep.dir + "/comparison.csv");
  REQUIRE(cmp.rows() == 3);
  const auto& all = cmp.row(2);
  CHECK(all[cmp.column("group")] == "all");
  CHECK(all[cmp.column("instances")] == "5");
  const double delta = (mean({-1.5, -2}) + mean({-1, -1, 2.5})) / 2;
  CHECK(*parse_double(all[cmp.column("delta_pp")]) == Approx(delta));
  CHECK(*parse_double(all[cmp.column("delta_pp")]) == Approx(carm_all - pre_all));  // the difference of the Avg columns
  CHECK(*parse_double(all[cmp.column("ci_low")]) <= delta);
  CHECK(*parse_double(all[cmp.column("ci_high")]) >= delta);
  CHECK(all[cmp.column("better")] == "1");  // A50's mean difference is negative, B50's positive
  CHECK(md.find("| carm | " + fixed2(carm_a - pre_a) + " [") != std::string::npos);  // Δ Avg seen: A50 alone
}

TEST_CASE("report: unfinished and failed points are marked, and cells say over how many seeds") {
  FakeSweep f;
  f.finish(0, {{"A50", {4, 6}}, {"B50", {10, 12}}});
  f.finish(2, {{"A50", {3, 5}}, {"B50", {10, 12}}});
  f.finish(3, {{"A50", {3, 4}}, {"B50", {9, 11}}});
  PointRecord failed;
  failed.status = "failed";
  failed.error = "exited with code 3";
  std::filesystem::create_directories(f.sweep.points[1].dir);
  write_point_record(f.sweep.points[1].dir, failed);
  const ReportOutcome out = write_report(f.sweep);
  CHECK(out.done == 3);
  CHECK(out.failed == 1);
  CHECK(out.markdown.find("| pre (1/2 done) |") != std::string::npos);
  CHECK(out.markdown.find("`pre-2`: exited with code 3") != std::string::npos);
  const CsvTable results = read_csv(f.sweep.dir + "/results.csv");
  REQUIRE(results.rows() == 7);  // 3 points x 2 datasets + the failed point's row
  CHECK(results.row(2)[0] == "pre-2");
  CHECK(results.row(2)[1] == "failed");
  CHECK(results.row(2)[results.column("dataset")] == "");
}

TEST_CASE("report: report.metric tabulates the gap after --improve, empty where a point did not improve") {
  FakeSweep f("report: {metric: gap_improved_pct, seen: [CVRP]}\n");
  f.finish(0, {{"A50", {4, 6}}, {"B50", {10, 12}}}, {{"A50", 1.25}, {"B50", 2.5}});
  f.finish(1, {{"A50", {5, 7}}, {"B50", {11, 13}}}, {{"A50", 1.75}, {"B50", 3.5}});
  f.finish(2, {{"A50", {3, 5}}, {"B50", {10, 12}}}, {{"A50", 0.5}, {"B50", 1.5}});
  f.finish(3, {{"A50", {3, 4}}, {"B50", {9, 11}}});  // evaluated without --improve
  const ReportOutcome out = write_report(f.sweep);
  INFO(out.markdown);
  CHECK(out.markdown.find("after nco-eval --improve") != std::string::npos);
  CHECK(out.markdown.find("| pre | 1.0K | " + fixed2(1.5) + " ± " + fixed2(sample_std({1.25, 1.75}))) != std::string::npos);
  CHECK(out.markdown.find("| carm | 1.0K | **" + fixed2(0.5) + " (n=1)** |") != std::string::npos);  // carm-2 has none
  const CsvTable results = read_csv(f.sweep.dir + "/results.csv");
  CHECK(results.row(0)[results.column("gap_improved_pct")] == format_double(1.25));
  CHECK(results.row(7)[results.column("gap_improved_pct")] == "");
  CHECK_THAT(error_of(sweep_file(f.dir, "stages: {train: true}\naxes:\n  - seed: [1]\nreport: {metric: gap_improve_pct}\n")),
             Catch::Contains("'report.metric' is 'gap_improve_pct'") && Catch::Contains("did you mean 'gap_improved_pct'"));
}

TEST_CASE("report: single-task rows take each dataset from the point that trained on its variant") {
  TempDir dir;
  const Sweep sw = load_sweep(sweep_file(dir, "dir: " + dir.file("out") + "\n"
                                              "axes:\n  - model.strategy: [pre, carm]\n  - env.variants: [[CVRP], [VRPTW]]\n"
                                              "set: {point.checkpoint: m.pt}\n"
                                              "report: {row: '{model.strategy}'}\n"
                                              "stages: {train: false, eval: {data: [a.pkl, b.pkl], seen_only: true}}\n"));
  REQUIRE(sw.points.size() == 4);
  CHECK(sw.points[1].name == "pre-VRPTW");
  CHECK(sw.eval.seen_only);
  CHECK(sw.points[0].fingerprint_text(sw.eval, sw.train).find("stages.eval.seen_only: true") != std::string::npos);
  // Each point evaluated its own variant's set only.
  const double values[4] = {2.0, 5.0, 1.0, 4.0};  // pre-CVRP, pre-VRPTW, carm-CVRP, carm-VRPTW
  for (std::size_t i = 0; i < 4; ++i) {
    const SweepPoint& p = sw.points[i];
    std::filesystem::create_directories(p.dir);
    const std::string fp = p.fingerprint_text(sw.eval, sw.train);
    write_file_atomic(point_files::fingerprint(p.dir), fp);
    const bool cvrp = i % 2 == 0;
    CsvTable summary({"dataset", "variant", "obj", "gap_pct"});
    summary.add_row({cvrp ? "A50" : "B50", cvrp ? "CVRP" : "VRPTW", "1", format_double(values[i])});
    summary.write(point_files::gaps(p.dir));
    PointRecord r;
    r.status = "done";
    r.fingerprint = sha256_hex(fp);
    write_point_record(p.dir, r);
  }
  const ReportOutcome out = write_report(sw);
  INFO(out.markdown);
  // Both variants are seen (each by its own point); one replicate per row, so no ± and no (n=).
  CHECK(out.markdown.find("| Configuration | Params | A50* | B50* | Avg seen | Best |") != std::string::npos);
  CHECK(out.markdown.find("| pre | – | 2.00 | 5.00 | 3.50 | 0/2 |") != std::string::npos);
  CHECK(out.markdown.find("| carm | – | **1.00** | **4.00** | **2.50** | 2/2 |") != std::string::npos);
}

TEST_CASE("every sweep file in configs/sweeps loads, expands and names its points apart") {
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(std::string(NCO_SOURCE_DIR) + "/configs/sweeps")) {
    if (entry.path().extension() != ".yaml") continue;
    INFO(entry.path().string());
    const Sweep sw = load_sweep(entry.path().string());
    CHECK_FALSE(sw.points.empty());
    CHECK_FALSE(sw.rows().empty());
    CHECK(sw.eval.enabled);
    ++files;
  }
  CHECK(files >= 17);  // the paper's eight tables at full scale and at CPU size, and the CPU reproduction
}
