// The apps as a user runs them: --help, outputs, exit codes, and one-line errors on bad input.
#include <catch2/catch.hpp>

#include <sstream>

#include <cmath>
#include <filesystem>
#include <map>
#include <cstdio>
#include <regex>

#include "core/atomic_file.h"
#include "core/csv.h"
#include "core/json_line.h"
#include "core/strings.h"
#include "problem/benchmark_files.h"
#include "problem/dataset.h"
#include "io/pickle.h"
#include "io/png.h"
#include "support/cli.h"
#include "support/skip.h"
#include "support/temp_dir.h"

using namespace nco;
using namespace nco::test;

namespace {

const std::string kSlice = std::string(NCO_TEST_DATA_DIR) + "/mvmoe/VRPB/";

}  // namespace

TEST_CASE("every app's --help explains every option") {
  const Result gen = run(bin("nco-gen") + " --help");
  CHECK(gen.code == 0);
  for (const char* opt : {"--protocol", "--variant", "--size", "--num", "--seed", "--capacity", "--out", "--config",
                          "--dump-config", "--threads", "KEY=VALUE"}) {
    CHECK(gen.output.find(opt) != std::string::npos);
  }
  const Result check = run(bin("nco-check") + " --help");
  CHECK(check.code == 0);
  for (const char* opt : {"--data", "--solutions", "--protocol", "--variant", "--offset", "--num", "--csv", "--quiet"}) {
    CHECK(check.output.find(opt) != std::string::npos);
  }
}

TEST_CASE("nco-gen writes the official .pkl layout, deterministically in the seed") {
  TempDir dir;
  const std::string args = " --protocol mvmoe --variant VRPTW --size 50 --num 100 --out ";
  const Result r = run(bin("nco-gen") + args + dir.file("a.pkl") + " --seed 1");
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK(r.output.find("wrote 100 instances (VRPTW, N=50, mvmoe protocol, capacity 40, seed 1)") != std::string::npos);
  REQUIRE(run(bin("nco-gen") + args + dir.file("b.pkl") + " --seed 1").code == 0);
  REQUIRE(run(bin("nco-gen") + args + dir.file("c.pkl") + " --seed 2").code == 0);
  CHECK(read_file(dir.file("a.pkl")) == read_file(dir.file("b.pkl")));
  CHECK(read_file(dir.file("a.pkl")) != read_file(dir.file("c.pkl")));
  LoadOptions o;
  o.variant = Variant::parse("VRPTW");
  const InstanceSet set = load_instances(dir.file("a.pkl"), o);
  CHECK(set.num == 100);
  CHECK(set.capacity[0] == 40.0f);
  if (!python_has("pickle")) NCO_SKIP(Missing::Tool, "python3 is not installed (the pickle interop check)");
  {
    // Python reads it with the official field layout: (depot [[x, y]], nodes, demand, capacity, service, tw_start, tw_end).
    const Result py = run("/usr/bin/python3 -c \"import pickle; d = pickle.load(open('" + dir.file("a.pkl") +
                          "', 'rb')); r = d[0]; assert len(d) == 100 and len(r) == 7 and len(r[0]) == 1 and len(r[0][0]) == 2; "
                          "assert len(r[1]) == 50 and len(r[2]) == 50 and r[3] == 40.0 and all(x == int(x) and 1 <= x <= 9 for x in r[2]); "
                          "assert all(abs(s - 0.2) < 1e-6 for s in r[4]); print('python ok')\"");
    CHECK(py.output == "python ok\n");
  }
}

TEST_CASE("nco-gen writes RouteFinder .npz that numpy reads") {
  TempDir dir;
  const std::string out = dir.file("vrpmbltw.npz");
  const Result r = run(bin("nco-gen") + " --protocol routefinder --variant OVRPMBLTW --size 20 --num 8 --seed 3 --out " + out);
  INFO(r.output);
  REQUIRE(r.code == 0);
  const InstanceSet set = load_instances(out);
  CHECK(set.variants[0] == Variant::parse("OVRPMBLTW"));
  if (!python_has("numpy")) NCO_SKIP(Missing::Tool, "python3-numpy is not installed (the numpy interop check)");
  {
    const Result py = run("/usr/bin/python3 -c \"import numpy as np; f = np.load('" + out +
                          "'); assert f['locs'].shape == (8, 21, 2) and f['time_windows'].shape == (8, 21, 2); "
                          "assert (f['backhaul_class'] == 2).all() and f['open_route'].dtype == bool and f['open_route'].all(); "
                          "print(sorted(f.keys()))\"");
    CHECK(py.output ==
          "['backhaul_class', 'demand_backhaul', 'demand_linehaul', 'distance_limit', 'locs', 'open_route', 'service_time', "
          "'speed', 'time_windows', 'vehicle_capacity']\n");
  }
}

TEST_CASE("nco-check reports per instance and ends with the summary line") {
  TempDir dir;
  const Result r = run(bin("nco-check") + " --data " + kSlice + "vrpb50_uniform.pkl --solutions " + kSlice +
                       "or_tools_200s_vrpb50_uniform.pkl --csv " + dir.file("out.csv"));
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK(std::regex_match(r.last_line(), std::regex("checked 20: 10 feasible, 10 infeasible, mean cost [0-9]+\\.[0-9]{6}, "
                                                   "mean reference [0-9]+\\.[0-9]{6}, max abs diff [0-9.e+-]+; "
                                                   "refused by rule: [a-z_+]+ [0-9]+(, [a-z_+]+ [0-9]+)*")));
  CHECK(r.output.find("instance 1: infeasible at step 2 (node 47 after 25): backhaul_capacity") != std::string::npos);
  const std::string csv = read_file(dir.file("out.csv"));
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 21);
  CHECK(csv.rfind("index,feasible,rule,step,node,prev_node,excess,violations,cost,reference,abs_diff\n", 0) == 0);
  const Result quiet = run(bin("nco-check") + " --quiet --offset 10 --num 5 --data " + kSlice + "vrpb50_uniform.pkl --solutions " +
                           kSlice + "or_tools_200s_vrpb50_uniform.pkl");
  CHECK(quiet.code == 0);
  CHECK(quiet.output.rfind("checked 5: ", 0) == 0);

  // --by-rule: per first violated rule, counts that add up to the infeasible total and agree with
  // the CSV's rule column.
  const Result by_rule = run(bin("nco-check") + " --quiet --by-rule --data " + kSlice + "vrpb50_uniform.pkl --solutions " + kSlice +
                             "or_tools_200s_vrpb50_uniform.pkl");
  INFO(by_rule.output);
  REQUIRE(by_rule.code == 0);
  std::map<std::string, int64_t> from_csv;
  const CsvTable verdicts = parse_csv(csv, "out.csv");
  for (std::size_t i = 0; i < verdicts.rows(); ++i) {
    if (verdicts.row(i)[verdicts.column("feasible")] == "0") ++from_csv[verdicts.row(i)[verdicts.column("rule")]];
  }
  std::istringstream lines(by_rule.output);
  std::string line;
  std::map<std::string, int64_t> from_table;
  int64_t total = -1;
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::string rule;
    int64_t n = 0;
    if (!(fields >> rule >> n) || rule == "checked") continue;
    if (rule == "total") total = n;
    else from_table[rule] = n;
  }
  CHECK(total == 10);
  CHECK(from_table == from_csv);
}

TEST_CASE("nco-check --by-rule on the published RouteFinder N=50 sets: the official env's 2149 refused PyVRP tours, by rule") {
  const std::string root = shared_dir() + "/data/routefinder";
  if (!std::filesystem::exists(root + "/cvrp/test/50_sol_pyvrp.npz")) {
    NCO_SKIP(Missing::Data, "the published RouteFinder test sets are not under " + root);
  }
  // The official RouteFinder environment refuses 2149 of the 24,000 tours, most of them exact
  // capacity fits that float32 fractions overshoot by one unit in the last place.
  int64_t refused = 0, by_rules = 0, rounding = 0, files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(root)) {
    const std::string dir = entry.path().string() + "/test/";
    if (!std::filesystem::exists(dir + "50_sol_pyvrp.npz")) continue;
    ++files;
    const Result r = run(bin("nco-check") + " --quiet --by-rule --data " + dir + "50.npz --solutions " + dir + "50_sol_pyvrp.npz");
    INFO(r.output);
    REQUIRE(r.code == 0);
    std::istringstream lines(r.output);
    std::string line;
    int64_t total = 0, listed = 0;
    while (std::getline(lines, line)) {
      std::istringstream fields(line);
      std::string rule;
      int64_t n = 0, small = 0;
      if (!(fields >> rule >> n)) continue;
      if (rule == "total") total = n;
      else if (fields >> small) listed += n, rounding += (rule.find("capacity") != std::string::npos ? small : 0);
    }
    std::smatch m;
    REQUIRE(std::regex_search(r.output, m, std::regex("([0-9]+) infeasible")));
    CHECK(total == std::stoll(m[1]));
    CHECK(listed == total);
    refused += total;
    by_rules += listed;
  }
  CHECK(files == 24);
  CHECK(refused == 2149);
  CHECK(by_rules == 2149);
  CHECK(rounding >= 1496);  // the exact fits: capacity refusals by less than 1e-6
}

TEST_CASE("nco-gen --dump-config prints the resolved configuration") {
  const Result r = run(bin("nco-gen") + " --dump-config --size 100 env.variants=[VRPL]");
  CHECK(r.code == 0);
  CHECK(r.output.find("size: 100") != std::string::npos);
  CHECK(r.output.find("variants: [VRPL]") != std::string::npos);
  CHECK(r.output.find("protocol: mvmoe") != std::string::npos);
}

TEST_CASE("every app that reads configurations lists every key with its type, default and help (--list-keys)") {
  for (const std::string app : {"nco-train", "nco-eval", "nco-gen", "nco-analyze similarity", "nco-analyze masks", "nco-bench"}) {
    INFO(app);
    const Result r = run(bin(app) + " --list-keys");
    REQUIRE(r.code == 0);
    // One block per key: "path  (type)  default: ...", then its help indented.
    std::size_t keys = 0, with_help = 0;
    std::istringstream lines(r.output);
    std::string line, previous;
    while (std::getline(lines, line)) {
      if (!line.empty() && line[0] != ' ') ++keys;
      else if (line.rfind("    ", 0) == 0 && line != "    (no help)" && !previous.empty() && previous[0] != ' ') ++with_help;
      previous = line;
    }
    CHECK(keys > 60);
    CHECK(with_help == keys);
    CHECK(r.output.find("train.batch_size  (int)  default: ") != std::string::npos);
    CHECK(r.output.find("model.strategy  (string)") != std::string::npos);
  }
  const Result sweep = run(bin("nco-sweep") + " --list-keys");
  CHECK(sweep.code == 0);
  CHECK(sweep.output.find("point.checkpoint") != std::string::npos);
  CHECK(sweep.output.find("train.batch_size") != std::string::npos);
}

TEST_CASE("NCO_ISA forces each decoder path: the official bits never move, fast attention runs at avx2 and avx512, nco-eval says which ran") {
  // The golden MTPOMO (heads of 16: a shape fast attention covers) on a bundled CVRP50 slice.
  const std::string data = std::string(NCO_TEST_DATA_DIR) + "/mvmoe/CVRP/";
  const std::string eval = bin("nco-eval") + " --from official --backbone mtpomo --checkpoint " + std::string(NCO_SOURCE_DIR) +
                           "/tests/golden/mtpomo/checkpoint_official.pt --data " + data + "cvrp50_uniform.pkl --reference " + data +
                           "hgs_cvrp50_uniform.pkl --num 6 --threads 1";
  nco::test::TempDir dir;
  auto per_instance = [&](const std::string& isa, bool fast) {
    const std::string out = dir.file(isa + (fast ? "_fast" : "") + ".csv");
    const Result r = run("NCO_ISA=" + isa + " " + eval + " --per-instance " + out + (fast ? " eval.fast_attention=true" : ""));
    INFO(r.output);
    REQUIRE(r.code == 0);
    return std::make_pair(r.output, slurp(out));
  };
  const auto [auto_log, official] = per_instance("auto", false);
  CHECK(auto_log.find("decoder: the official operations at the official code's bits, instruction set ") != std::string::npos);
  // AVX2 (the one-pass softmax at torch's bits) and portable (torch's operations alone) decode the
  // same bits as the default.
  for (const std::string isa : {"avx2", "portable"}) {
    INFO(isa);
    const auto [log, csv] = per_instance(isa, false);
    CHECK(log.find("instruction set " + isa) != std::string::npos);
    CHECK(csv == official);
  }
  // Asked for fast attention, portable falls back to the official path and says so.
  const auto [portable_log, portable_csv] = per_instance("portable", true);
  CHECK(portable_log.find("eval.fast_attention needs avx2 or avx512, the instruction set here is portable") != std::string::npos);
  CHECK(portable_csv == official);
  // Fast attention itself at each instruction set this CPU has: the golden model's tours come out
  // the same (test_golden_models asserts it for every model), hence the same objectives.
  int compared = 0;
  for (const std::string isa : {"avx2", "auto"}) {
    INFO(isa);
    const auto [fast_log, fast_csv] = per_instance(isa, true);
    if (fast_log.find("decoder: fast attention (nco's ") == std::string::npos) continue;
    ++compared;
    const CsvTable a = parse_csv(official, "official"), b = parse_csv(fast_csv, "fast");
    REQUIRE(a.rows() == b.rows());
    for (std::size_t r = 0; r < a.rows(); ++r) {
      const double x = *parse_double(a.row(r)[a.column("obj")]), y = *parse_double(b.row(r)[b.column("obj")]);
      CHECK(std::abs(x - y) <= 1e-6 * x);
    }
  }
  if (compared == 0) WARN("this CPU lacks AVX2 and AVX-512: fast attention itself not compared");
  check_error(run("NCO_ISA=sse9 " + eval), 2, "NCO_ISA='sse9': expected auto, avx512, avx2 or portable");
}

TEST_CASE("bad input gives one line naming the problem and a non-zero exit") {
  TempDir dir;
  const std::string gen = bin("nco-gen") + " --num 4 --out " + dir.file("x.pkl");
  check_error(run(gen + " --variant VRPXX"), 2, "unknown VRP variant 'VRPXX'");
  const auto cfg = dir.write("typo.yaml", "env:\n  sise: 20\n");
  check_error(run(gen + " --config " + cfg), 2, cfg + ":2: unknown key 'env.sise' (did you mean 'env.size'?)");
  check_error(run(gen + " env.size=abc"), 2, "key 'env.size': expected an integer, got 'abc'");
  check_error(run(gen + " --protocol mvmoe --variant VRPMB"), 2, "does not exist in the mvmoe protocol");
  check_error(run(bin("nco-gen") + " --num 4 --out " + dir.file("no/dir/x.pkl")), 3, dir.file("no/dir/x.pkl"));

  const std::string check = bin("nco-check");
  const std::string sols = " --solutions " + kSlice + "or_tools_200s_vrpb50_uniform.pkl";
  check_error(run(check + " --data " + dir.file("missing_vrpb50.pkl") + sols), 3, "missing_vrpb50.pkl: no such file");
  const std::string whole = read_file(kSlice + "vrpb50_uniform.pkl");
  const auto cut = dir.write("cut_vrpb50.pkl", whole.substr(0, whole.size() / 2));
  check_error(run(check + " --data " + cut + sols), 3, "truncated");
  // A solution file with fewer records than instances.
  io::pickle::Writer few;
  few.empty_list();
  const auto short_sols = dir.write("few.pkl", few.finish());
  check_error(run(check + " --data " + kSlice + "vrpb50_uniform.pkl --solutions " + short_sols), 3,
              "the file has 0");
  // NaN coordinates and a demand above capacity.
  for (const auto& [name, x, demand] : {std::tuple<const char*, double, double>{"nan_cvrp.pkl", std::nan(""), 1.0},
                                        {"heavy_cvrp.pkl", 0.5, 55.0}}) {
    io::pickle::Writer w;
    w.empty_list().mark().mark();
    const double depot[2] = {0.5, 0.5}, node[2] = {x, 0.25}, d[1] = {demand};
    w.empty_list().mark().float_list(depot, 2).appends();
    w.empty_list().mark().float_list(node, 2).appends();
    w.float_list(d, 1).number(50).tuple().appends();
    const auto path = dir.write(name, w.finish());
    check_error(run(check + " --data " + path + " --solutions " + short_sols), 3,
                std::isnan(x) ? "record 0: node 1: coordinate (nan, 0.25) is not finite" : "exceeds the capacity 50");
  }
  const Result missing_arg = run(check);
  CHECK(missing_arg.code != 0);
  CHECK(missing_arg.output.find("--data is required") != std::string::npos);
}

TEST_CASE("nco-import converts official checkpoints both ways and describes models") {
  TempDir dir;
  const std::string golden = std::string(NCO_TEST_DATA_DIR) + "/../golden/";
  const std::string imp = bin("nco-import");
  const Result help = run(imp + " --help");
  CHECK(help.code == 0);
  for (const char* opt : {"--from", "--to", "--backbone", "--heads", "--checkpoint", "--out", "--problem", "--epoch", "--describe"}) {
    CHECK(help.output.find(opt) != std::string::npos);
  }
  const Result in = run(imp + " --from official --backbone mvmoe --checkpoint " + golden + "mvmoe4e/weights.pt --out " + dir.file("m.pt"));
  INFO(in.output);
  REQUIRE(in.code == 0);
  CHECK(in.output.find("imported mvmoe (1305984 parameters: d=128, 2 encoder layers") != std::string::npos);
  const Result out = run(imp + " --to official --checkpoint " + dir.file("m.pt") + " --out " + dir.file("epoch-3.pt") + " --epoch 3");
  CHECK(out.code == 0);
  const Result describe = run(imp + " --describe --checkpoint " + dir.file("m.pt"));
  CHECK(describe.code == 0);
  CHECK(describe.last_line() == "parameters: 1305984");
  const Result official = run(imp + " --describe --from official --backbone mvmoe --checkpoint " + dir.file("epoch-3.pt"));
  CHECK(official.last_line() == "parameters: 1305984");

  check_error(run(imp + " --from official --backbone mtpomo --checkpoint " + golden + "mvmoe4e/weights.pt --out " + dir.file("x.pt")),
              3, "a mixture-of-experts checkpoint cannot be a mtpomo model");
  check_error(run(imp + " --from official --backbone mvmoe --checkpoint " + kSlice + "vrpb50_uniform.pkl --out " + dir.file("x.pt")),
              3, "not a PyTorch zip checkpoint");
  const std::string bytes = read_file(golden + "mtpomo/weights.pt");
  check_error(run(imp + " --from official --backbone mtpomo --checkpoint " + dir.write("cut.pt", bytes.substr(0, 4000)) + " --out " +
                  dir.file("x.pt")),
              3, "cut.pt");
  check_error(run(imp + " --checkpoint " + golden + "mtpomo/weights.pt --out " + dir.file("x.pt")), 3, "not an nco model file");
  check_error(run(imp + " --from official --checkpoint " + golden + "mtpomo/weights.pt --out " + dir.file("x.pt")), 2, "needs --backbone");
}

TEST_CASE("nco-import reads official RF-TE and CaDA checkpoints, and Python reads the exports back as the originals") {
  const std::string shared = std::string(NCO_SHARED_DIR) + "/golden/";
  if (!file_exists(shared + "routefinder/model/rf_te_seed1234_state_dict.pt")) {
    NCO_SKIP(Missing::Data, "no official RF-TE and CaDA goldens under " + shared);
  }
  TempDir dir;
  const std::string imp = bin("nco-import");
  const Result rf = run(imp + " --from official --backbone routefinder --checkpoint " + shared +
                        "routefinder/model/rf_te_seed1234_state_dict.pt --out " + dir.file("rf.pt"));
  INFO(rf.output);
  REQUIRE(rf.code == 0);
  CHECK(rf.output.find("imported routefinder (1677824 parameters: d=128, 6 encoder layers") != std::string::npos);
  const Result cada = run(imp + " --from official --backbone cada --checkpoint " + shared +
                          "cada/model/cada_seed1234_state_dict.pt --out " + dir.file("cada.pt"));
  INFO(cada.output);
  REQUIRE(cada.code == 0);
  CHECK(cada.output.find("imported cada (3421488 parameters") != std::string::npos);
  CHECK(cada.output.find("attention feasible_bias") != std::string::npos);
  check_error(run(imp + " --from official --backbone routefinder --checkpoint " + shared + "cada/model/cada_seed1234_state_dict.pt --out " +
                  dir.file("x.pt")),
              3, "not a routefinder checkpoint: no tensor 'encoder.init_embedding.project_customers_feats.weight'");

  const Result back = run(imp + " --to official --checkpoint " + dir.file("rf.pt") + " --out " + dir.file("rf_official.pt"));
  REQUIRE(back.code == 0);
  if (!python_has("torch")) NCO_SKIP(Missing::Tool, "python3-torch is not installed (the export was written; not read back)");
  // What RL4CO does with a policy checkpoint: a plain {name: tensor} dict, equal to the original.
  const Result py = run("/usr/bin/python3 -c \"import torch; a = torch.load('" + dir.file("rf_official.pt") + "'); b = torch.load('" +
                        shared + "routefinder/model/rf_te_seed1234_state_dict.pt'); "
                        "assert list(a) == list(b) and all(torch.equal(a[k], b[k]) for k in a); print('same', len(a))\"");
  INFO(py.output);
  CHECK(py.last_line() == "same 61");
  // CaDA's Tester loads checkpoint['model_state_dict'].
  REQUIRE(run(imp + " --to official --checkpoint " + dir.file("cada.pt") + " --out " + dir.file("cada_official.pt")).code == 0);
  const Result py_cada = run("/usr/bin/python3 -c \"import torch; a = torch.load('" + dir.file("cada_official.pt") +
                             "')['model_state_dict']; b = torch.load('" + shared + "cada/model/cada_seed1234_state_dict.pt'); "
                             "assert list(a) == list(b) and all(torch.equal(a[k], b[k]) for k in a); print('same', len(a))\"");
  INFO(py_cada.output);
  CHECK(py_cada.last_line() == "same 162");
}

namespace {

std::string smoke_config() { return std::string(NCO_TEST_DATA_DIR) + "/../../configs/cpu/smoke.yaml"; }

std::string digest_line(const Result& r) {
  const std::string last = r.last_line();
  return last.rfind("weights sha256: ", 0) == 0 ? last : "(no digest: " + last + ")";
}

}  // namespace

TEST_CASE("nco-train: help, describe and the configuration checks") {
  TempDir dir;
  const std::string train = bin("nco-train");
  const Result help = run(train + " --help");
  CHECK(help.code == 0);
  for (const char* opt : {"--config", "--resume", "--describe", "--dump-config", "KEY=VALUE"}) {
    CHECK(help.output.find(opt) != std::string::npos);
  }
  const Result describe = run(train + " --config " + std::string(NCO_TEST_DATA_DIR) + "/../../configs/mvmoe_carm.yaml --describe");
  CHECK(describe.code == 0);
  CHECK(describe.last_line() == "parameters: 3699968");
  const std::string base = train + " --config " + smoke_config() + " run.dir=" + dir.file("r");
  check_error(run(base + " train.bacth_size=3"), 2, "unknown key 'train.bacth_size' (did you mean 'train.batch_size'?)");
  check_error(run(base + " train.epochs=many"), 2, "key 'train.epochs': expected an integer");
  check_error(run(base + " 'train.validation_files=[" + dir.file("nope.pkl") + "]'"), 2, "nope.pkl does not exist");
  check_error(run(train + " --config " + smoke_config() + " run.dir=/proc/nco-cannot-write"), 3, "/proc/nco-cannot-write");
  CHECK_FALSE(file_exists(dir.file("r/config.resolved.yaml")));  // nothing was started
}

TEST_CASE("nco-train: a run stopped by SIGTERM or killed resumes to the uninterrupted weights") {
  TempDir dir;
  const std::string train = bin("nco-train");
  const std::string options = " train.epochs=5 train.instances_per_epoch=128 train.checkpoint_every_steps=2";
  const Result whole = run(train + " --config " + smoke_config() + options + " run.dir=" + dir.file("whole"));
  REQUIRE(whole.code == 0);
  const std::string expected = digest_line(whole);
  for (const char* sig : {"TERM", "KILL"}) {
    DYNAMIC_SECTION("SIG" << sig) {
      const std::string run_dir = dir.file(std::string("stopped_") + sig);
      // Start, wait until a few checkpointed steps exist, then signal it.
      const std::string cmd = train + " --config " + smoke_config() + options + " run.dir=" + run_dir + " > " + run_dir +
                              ".log 2>&1 & pid=$!; for i in $(seq 1200); do [ -f " + run_dir + "/checkpoints/last.pt ] && break; sleep 0.05; done; "
                              "sleep 0.3; kill -" + sig + " $pid; wait $pid; echo exit=$?";
      const Result stopped = run("bash -c '" + cmd + "'");
      INFO(stopped.output);
      CHECK(stopped.output.find(std::string("exit=") + (std::string(sig) == "TERM" ? "143" : "137")) != std::string::npos);
      const Result resumed = run(train + " --resume " + run_dir);
      INFO(resumed.output);
      CHECK(resumed.code == 0);
      CHECK(digest_line(resumed) == expected);
    }
  }
  // Resuming with a configuration that is not the run's is refused.
  check_error(run(train + " --resume " + dir.file("whole") + " --config " + smoke_config() + " train.lr=0.5 run.dir=" +
                  dir.file("whole")),
              2, "train.lr: 0.001 -> 0.5");
  check_error(run(train + " --resume " + dir.file("missing")), 2, "no such run directory");
}

TEST_CASE("nco-train --nproc 2 reaches the weights of one process with 2 shards, and a killed worker stops the run that --resume finishes") {
  TempDir dir;
  const std::string train = bin("nco-train");
  const std::string options = " train.epochs=5 train.instances_per_epoch=128 train.checkpoint_every_steps=2 train.dist_timeout=20";
  const Result single = run(train + " --config " + smoke_config() + options + " train.shards=2 run.dir=" + dir.file("single"));
  REQUIRE(single.code == 0);
  const Result two = run(train + " --nproc 2 --config " + smoke_config() + options + " run.dir=" + dir.file("two"));
  INFO(two.output);
  REQUIRE(two.code == 0);
  CHECK(digest_line(two) == digest_line(single));
  CHECK(read_file(dir.file("two/validation.csv")) == read_file(dir.file("single/validation.csv")));
  const Result again = run(train + " --nproc 2 --config " + smoke_config() + options + " run.dir=" + dir.file("again"));
  CHECK(digest_line(again) == digest_line(two));
  // Three ranks add their gradients in rank order too: the bits of one process with 3 shards.
  const Result three_ranks = run(train + " --nproc 3 --config " + smoke_config() + " train.batch_size=15 run.dir=" + dir.file("r3"));
  const Result three_shards = run(train + " --config " + smoke_config() + " train.batch_size=15 train.shards=3 run.dir=" + dir.file("s3"));
  INFO(three_ranks.output);
  CHECK(three_ranks.code == 0);
  CHECK(digest_line(three_ranks) == digest_line(three_shards));
  // MVMoE: the ranks sum their MoE balance terms per call and decode in lockstep: the bits of one process too.
  const std::string mv = " model.backbone=mvmoe train.epochs=2 train.instances_per_epoch=64";
  const Result mv_two = run(train + " --nproc 2 --config " + smoke_config() + mv + " run.dir=" + dir.file("mv2"));
  const Result mv_single = run(train + " --config " + smoke_config() + mv + " train.shards=2 run.dir=" + dir.file("mv1"));
  INFO(mv_two.output);
  CHECK(mv_two.code == 0);
  CHECK(digest_line(mv_two) == digest_line(mv_single));

  // SIGKILL worker 1 once checkpointed steps exist: the launcher stops, names the worker, exits non-zero.
  const std::string run_dir = dir.file("killed");
  const std::string cmd = train + " --nproc 2 --config " + smoke_config() + options + " run.dir=" + run_dir + " > " + run_dir +
                          ".log 2>&1 & pid=$!; for i in $(seq 1200); do [ -f " + run_dir +
                          "/checkpoints/last.pt ] && break; sleep 0.05; done; sleep 0.3; "
                          "kill -KILL $(pgrep -P $pid | sed -n 2p); start=$(date +%s); wait $pid; echo exit=$? after=$(( $(date +%s) - start ))";
  const Result killed = run("bash -c '" + cmd + "'");
  const std::string log = read_file(run_dir + ".log");
  INFO(killed.output << log);
  CHECK(killed.output.find("exit=137") != std::string::npos);
  CHECK(log.find("worker 1 of 2 was killed by signal 9") != std::string::npos);
  const auto after = killed.output.find("after=");
  REQUIRE(after != std::string::npos);
  CHECK(std::stoi(killed.output.substr(after + 6)) <= 30);  // within the 20 s timeout (and the grace)
  const Result resumed = run(train + " --nproc 2 --resume " + run_dir);
  INFO(resumed.output);
  CHECK(resumed.code == 0);
  CHECK(digest_line(resumed) == digest_line(two));
  // A rank count that does not match the run's shards is refused.
  const Result three = run(train + " --nproc 3 --resume " + dir.file("two"));
  CHECK(three.code != 0);
  CHECK(three.output.find("runs one shard per rank; train.shards is 2") != std::string::npos);
}

namespace {

// Rows of a CSV file as field vectors (no quoted fields in what nco-eval writes here).
std::vector<std::vector<std::string>> csv_rows(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  for (const auto& line : split(read_file(path), '\n')) {
    if (!line.empty()) rows.push_back(split(line, ','));
  }
  return rows;
}

}  // namespace

TEST_CASE("nco-eval --nproc 2 writes the CSVs of one process") {
  TempDir dir;
  const std::string golden = std::string(NCO_TEST_DATA_DIR) + "/../golden/";
  const std::string args = " --from official --backbone mtpomo --checkpoint " + golden + "mtpomo/weights.pt --data " + kSlice +
                           "vrpb50_uniform.pkl --reference " + kSlice + "or_tools_200s_vrpb50_uniform.pkl --num 9";
  std::vector<std::vector<std::vector<std::string>>> summaries;
  for (const char* n : {"1", "2"}) {
    const Result r = run(bin("nco-eval") + " --nproc " + n + args + " --out " + dir.file(std::string("s") + n + ".csv") +
                         " --per-instance " + dir.file(std::string("p") + n + ".csv"));
    INFO(r.output);
    REQUIRE(r.code == 0);
    auto rows = csv_rows(dir.file(std::string("s") + n + ".csv"));
    for (auto& row : rows) row.erase(row.begin() + 12, row.begin() + 14);  // time_s, instances_per_s
    summaries.push_back(rows);
  }
  CHECK(read_file(dir.file("p1.csv")) == read_file(dir.file("p2.csv")));
  CHECK(summaries[0] == summaries[1]);
  CHECK(csv_rows(dir.file("p1.csv")).size() == 10);  // header + 9 instances
}

TEST_CASE("nco-eval: a freshly trained model on a suite, official checkpoints, and bad input") {
  TempDir dir;
  const std::string eval = bin("nco-eval");
  const std::string golden = std::string(NCO_TEST_DATA_DIR) + "/../golden/";
  const Result help = run(eval + " --help");
  CHECK(help.code == 0);
  for (const char* opt : {"--checkpoint", "--from", "--backbone", "--data", "--reference", "--suite", "--num", "--offset",
                          "--aug", "--out", "--per-instance", "--describe", "--config", "mvmoe50", "cvrplib-x", "solomon"}) {
    CHECK(help.output.find(opt) != std::string::npos);
  }

  // Train the smoke model, then evaluate it on the bundled slices laid out like the published data.
  REQUIRE(run(bin("nco-train") + " --config " + smoke_config() + " train.epochs=1 run.dir=" + dir.file("run")).code == 0);
  const std::string model = dir.file("run/model.pt");
  const Result suite = run(eval + " --checkpoint " + model + " --suite mvmoe50 data.root=" + NCO_TEST_DATA_DIR +
                           " --num 3 --offset 2 --out " + dir.file("gaps.csv") + " --per-instance " + dir.file("rows.csv"));
  INFO(suite.output);
  REQUIRE(suite.code == 0);
  const auto rows = csv_rows(dir.file("gaps.csv"));
  REQUIRE(rows.size() == 17);
  const std::vector<std::string> header{"backbone", "strategy", "checkpoint", "dataset", "variant", "size", "instances",
                                        "augment", "obj", "ref_obj", "gap_pct", "ref_name", "time_s", "instances_per_s"};
  CHECK(std::vector<std::string>(rows[0].begin(), rows[0].begin() + 14) == header);
  CHECK(rows[1][0] == "mtpomo");
  CHECK(rows[1][1] == "carm");
  CHECK(rows[1][3] == "CVRP50");
  CHECK(rows[1][6] == "3");
  CHECK(rows[1][7] == "8");
  CHECK(rows[1][11] == "hgs");
  CHECK(rows[2][11] == "or_tools_200s");
  const auto per = csv_rows(dir.file("rows.csv"));
  REQUIRE(per.size() == 1 + 16 * 3);
  // Every summary gap is the mean of its dataset's per-instance gaps (as the official testers report it).
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto gap = parse_double(rows[r][10]);
    REQUIRE(gap);
    double sum = 0;
    int n = 0;
    for (std::size_t i = 1; i < per.size(); ++i) {
      if (per[i][0] != rows[r][3]) continue;
      sum += *parse_double(per[i][4]);
      ++n;
    }
    INFO(rows[r][3]);
    CHECK(n == 3);
    CHECK(*gap == Approx(sum / n).epsilon(1e-12));
  }
  CHECK(per[1][0] == "CVRP50");
  CHECK(per[1][1] == "2");  // file indices, from --offset
  CHECK(suite.output.find("CVRP50") != std::string::npos);
  CHECK(suite.last_line().find("peak memory") != std::string::npos);

  if (python_has("csv")) {  // the markdown half of scripts/plot_gaps.py needs only the standard library
    const std::string script = std::string(NCO_TEST_DATA_DIR) + "/../../scripts/plot_gaps.py";
    const Result md = run("/usr/bin/python3 " + script + " " + dir.file("gaps.csv") + " --md " + dir.file("gaps.md"));
    INFO(md.output);
    CHECK(md.code == 0);
    const std::string table = read_file(dir.file("gaps.md"));
    CHECK(table.rfind("| Method | CVRP50 | OVRP50 |", 0) == 0);
    CHECK(table.find("| MTPOMO CARM | ") != std::string::npos);
  }

  const Result describe = run(eval + " --checkpoint " + model + " --describe");
  CHECK(describe.last_line().rfind("parameters: ", 0) == 0);
  const Result official = run(eval + " --from official --backbone mtpomo --checkpoint " + golden + "mtpomo/checkpoint_official.pt --describe");
  CHECK(official.last_line() == "parameters: 463104");

  // Bad input: one line, naming the problem.
  const std::string data = std::string(NCO_TEST_DATA_DIR) + "/mvmoe/CVRP/";
  check_error(run(eval + " --checkpoint " + model + " --suite mvmoe5"), 2, "did you mean 'mvmoe50'");
  check_error(run(eval + " --checkpoint " + model + " --data " + dir.file("none.pkl")), 3, "none.pkl: no such file");
  check_error(run(eval + " --checkpoint " + model + " --data " + data + "cvrp50_uniform.pkl --reference " + data +
                  "hgs_cvrp50_uniform.pkl --reference " + data + "hgs_cvrp50_uniform.pkl"),
              2, "one --reference per --data");
  check_error(run(eval + " --checkpoint " + model + " --config " + smoke_config() + " model.backbone=mvmoe --data " + data +
                  "cvrp50_uniform.pkl"),
              2, "model.backbone is mtpomo in the checkpoint");
  check_error(run(eval + " --from official --backbone mvmoe --checkpoint " + golden + "mtpomo/checkpoint_official.pt --data " +
                  data + "cvrp50_uniform.pkl"),
              3, "checkpoint_official.pt");
  check_error(run(eval + " --checkpoint " + model), 2, "nothing to evaluate");
  check_error(run(eval + " --checkpoint " + model + " --data " + data + "cvrp50_uniform.pkl --aug 2"), 2, "eval.aug");
}

TEST_CASE("nco-bench train and eval print one valid JSON line per workload, and compare tabulates two runs") {
  // A smoke test that the modes run and report consistent figures; not a timed test.
  TempDir dir;
  const std::string common = " --size 20 --set model.encoder_layers=1 --set model.embedding_dim=32 --set model.heads=4";
  const auto train = run(bin("nco-bench") + " train --batch 4 --repeats 1 --strategy pre --strategy carm" + common +
                         " --out " + dir.file("a.jsonl"));
  INFO(train.output);
  REQUIRE(train.code == 0);
  const auto eval = run(bin("nco-bench") + " eval --instances 3 --backbone routefinder --threads 2" + common +
                        " --out " + dir.file("b.jsonl"));
  INFO(eval.output);
  REQUIRE(eval.code == 0);
  std::vector<JsonObject> lines;
  for (const auto& file : {dir.file("a.jsonl"), dir.file("b.jsonl")}) {
    for (const auto& text : split(read_file(file), '\n')) {
      if (!text.empty()) lines.push_back(parse_json_line(text, file));
    }
  }
  REQUIRE(lines.size() == 3);
  for (const auto& o : lines) {
    const bool is_train = json_string(o, "mode") == "train";
    INFO(json_string(o, "workload"));
    CHECK(json_number(o, "instances_per_s", 0) > 0);
    CHECK(json_number(o, is_train ? "s_per_step" : "s_per_instance", 0) > 0);
    CHECK(json_number(o, "decode_steps_per_rollout", 0) >= 21);  // at least every customer and the depot
    CHECK(json_number(o, "peak_rss_gib", 0) > 0);
    CHECK(json_number(o, "gflop_per_instance", 0) > 0);
    CHECK(json_number(o, "mm_gflop_per_s", 0) > 0);
    const double fraction = json_number(o, "fraction_of_mm", -1);
    CHECK(fraction > 0);
    CHECK(fraction < 1);
    CHECK(json_number(o, "gflop_per_s", 0) == Approx(fraction * json_number(o, "mm_gflop_per_s", 0)).epsilon(1e-3));
  }
  CHECK(json_number(lines[0], "shards", 0) == 2);  // MTPOMO's batch splits by default
  const auto table = run(bin("nco-bench") + " compare " + dir.file("a.jsonl") + " " + dir.file("a.jsonl"));
  INFO(table.output);
  CHECK(table.code == 0);
  CHECK(table.output.find("| train mtpomo carm N=20 batch=4") != std::string::npos);
  CHECK(table.output.find("| 1.00x |") != std::string::npos);
  CHECK(table.output.find("| — |") == std::string::npos);
  // Without the FLOP pass a line has no fraction of the mm rate: the table says so, not 0 %.
  const auto quick = run(bin("nco-bench") + " train --batch 4 --repeats 1 --strategy pre --no-flops --threads 1 --profile-ops 5" +
                         common + " --out " + dir.file("c.jsonl"));
  INFO(quick.output);
  REQUIRE(quick.code == 0);
  // The profile by category: the shares of the worker time and what lies outside the operators
  // make the whole of it.
  const auto profiled = parse_json_line(split(read_file(dir.file("c.jsonl")), '\n')[0], "c.jsonl");
  double shares = json_number(profiled, "share_outside_ops", -1);
  for (const char* c : {"products", "softmax_norm", "sampling", "memory", "views", "autograd", "elementwise"}) {
    const double share = json_number(profiled, std::string("share_") + c, -1);
    CHECK(share >= 0);
    shares += share;
  }
  CHECK(json_number(profiled, "share_products", 0) > 0);
  // The line prints 6 significant digits: each of the 8 shares (< 1) is off by at most 5e-7.
  CHECK(shares == Approx(1.0).margin(8 * 5e-7));
  CHECK(quick.output.find("by category") != std::string::npos);
  const auto dashed = run(bin("nco-bench") + " compare " + dir.file("a.jsonl") + " " + dir.file("c.jsonl"));
  INFO(dashed.output);
  CHECK(dashed.output.find("| train mtpomo pre N=20 batch=4") != std::string::npos);
  CHECK(dashed.output.find("| — |") != std::string::npos);
  write_file_atomic(dir.file("bad.jsonl"), "{\"workload\": \"x\", \"s\": [1]}\n");
  check_error(run(bin("nco-bench") + " compare " + dir.file("bad.jsonl") + " " + dir.file("a.jsonl")), 3, "bad.jsonl:1");
}

TEST_CASE("nco-bench kernels times the fused kernels at every instruction set, with their counted FLOPs") {
  TempDir dir;
  const auto out = run(bin("nco-bench") + " kernels --size 20 --size 3 --repeats 1 --out " + dir.file("k.jsonl"));
  INFO(out.output);
  REQUIRE(out.code == 0);
  std::vector<JsonObject> lines;
  for (const auto& text : split(read_file(dir.file("k.jsonl")), '\n')) {
    if (!text.empty()) lines.push_back(parse_json_line(text, "k.jsonl"));
  }
  if (lines.empty()) NCO_SKIP(Missing::Tool, "this CPU runs neither the AVX2 nor the AVX-512 kernels");
  // Four kernels per instruction set and size: the forward, the forward keeping its weights, the
  // weights alone (a backward's recomputation), the backward.
  REQUIRE(lines.size() % 8 == 0);
  for (const auto& o : lines) {
    INFO(json_string(o, "workload"));
    const double p = json_number(o, "rows", 0), m = json_number(o, "width", 0), h = json_number(o, "heads", 0);
    CHECK(m == p + 1);
    CHECK(h == 8);
    // Products of q k^T's size, 2 P M 16 FLOPs per head each: two forward (one for the weights
    // alone), four backward.
    const std::string kernel = json_string(o, "kernel");
    const double products = kernel == "glimpse_backward" ? 4 : kernel == "glimpse_weights_only" ? 1 : 2;
    CHECK(json_number(o, "gflop_per_call", 0) == Approx(products * 2 * h * p * m * 16 / 1e9).epsilon(1e-5));
    CHECK(json_number(o, "us_per_call", 0) > 0);
    CHECK(json_number(o, "gflop_per_s", 0) ==
          Approx(json_number(o, "gflop_per_call", 0) / (json_number(o, "us_per_call", 0) * 1e-6)).epsilon(1e-4));
    CHECK(json_number(o, "fraction_of_mm", 0) > 0);
  }
  check_error(run(bin("nco-bench") + " kernels --size 0"), 2, "--size 0");
}

TEST_CASE("nco-bench eval with eval.fast_attention decodes through the fast kernels and says so") {
  // Heads of 16 (the kernels' width): 64 dimensions over 4 heads.
  auto json_bool = [](const JsonObject& o, const char* key) {
    const auto it = o.find(key);
    return it != o.end() && std::holds_alternative<bool>(it->second) && std::get<bool>(it->second);
  };
  TempDir dir;
  const std::string common = " eval --instances 2 --size 20 --no-flops --set model.encoder_layers=1 --set model.embedding_dim=64"
                             " --set model.heads=4 --profile-ops 60 --out ";
  const auto fast = run(bin("nco-bench") + common + dir.file("fast.jsonl") + " --set eval.fast_attention=true");
  INFO(fast.output);
  REQUIRE(fast.code == 0);
  const auto line = parse_json_line(split(read_file(dir.file("fast.jsonl")), '\n')[0], "fast.jsonl");
  if (!json_bool(line, "fast_attention")) NCO_SKIP(Missing::Tool, "this CPU has no AVX-512: the fast kernels do not run");
  CHECK(fast.output.find("nco::fast_glimpse") != std::string::npos);
  CHECK(fast.output.find("nco::fast_pointer") != std::string::npos);
  CHECK(fast.output.find("nco::blocked_glimpse") == std::string::npos);
  // The default: the official path, and the line says so.
  const auto official = run(bin("nco-bench") + common + dir.file("official.jsonl"));
  REQUIRE(official.code == 0);
  CHECK_FALSE(json_bool(parse_json_line(split(read_file(dir.file("official.jsonl")), '\n')[0], "official.jsonl"), "fast_attention"));
  CHECK(official.output.find("nco::fast_glimpse") == std::string::npos);
  CHECK(official.output.find("nco::blocked_glimpse") != std::string::npos);
}

TEST_CASE("nco-bench train with train.fast_attention trains through the fused glimpse backward and says so") {
  TempDir dir;
  const auto out = run(bin("nco-bench") + " train --batch 4 --repeats 1 --size 20 --no-flops --threads 1 --profile-ops 80"
                       " --set model.encoder_layers=1 --set model.embedding_dim=64 --set model.heads=4"
                       " --set train.fast_attention=true --set train.saved_activations_mib=0 --out " + dir.file("t.jsonl"));
  INFO(out.output);
  REQUIRE(out.code == 0);
  const auto line = parse_json_line(split(read_file(dir.file("t.jsonl")), '\n')[0], "t.jsonl");
  const auto it = line.find("fast_attention");
  REQUIRE(it != line.end());
  if (!std::get<bool>(it->second)) NCO_SKIP(Missing::Tool, "this CPU runs neither the AVX2 nor the AVX-512 kernels");
  // Both instruction sets that run the fused forward run the fused backward too.
  CHECK(out.output.find("nco::fast_glimpse_backward") != std::string::npos);
  CHECK(out.output.find("nco::fast_glimpse\n") != std::string::npos);  // the forward, as no weights are kept
}

TEST_CASE("nco-analyze: similarity heatmaps and summaries of two models, the masks table, and bad input") {
  TempDir dir;
  const std::string analyze = bin("nco-analyze");
  const Result help = run(analyze + " similarity --help");
  CHECK(help.code == 0);
  for (const char* opt : {"--checkpoint", "--label", "--from", "--data", "--suite", "--gamma", "--index", "--start", "--num",
                          "--batch", "--out", "the combined glimpse heads"}) {
    CHECK(help.output.find(opt) != std::string::npos);
  }
  const Result masks_help = run(analyze + " masks --help");
  CHECK(masks_help.code == 0);
  CHECK(masks_help.output.find("--reference") != std::string::npos);

  // Two tiny models of the same run, PRE and FGE.
  for (const char* s : {"pre", "fge"}) {
    REQUIRE(run(bin("nco-train") + " --config " + smoke_config() + " train.epochs=1 model.strategy=" + s + " run.dir=" +
                dir.file(std::string("run_") + s)).code == 0);
  }
  const std::string data = std::string(NCO_TEST_DATA_DIR) + "/mvmoe/VRPTW/vrptw50_uniform.pkl";
  const std::string out = dir.file("sim");
  const Result sim = run(analyze + " similarity --checkpoint " + dir.file("run_pre/model.pt") + " --checkpoint " +
                         dir.file("run_fge/model.pt") + " --label PRE --label FGE --data " + data + " --index 1 --num 4 --out " + out);
  INFO(sim.output);
  REQUIRE(sim.code == 0);
  CHECK(sim.output.find("| vrptw50_uniform | PRE | 4 |") != std::string::npos);
  CHECK(sim.output.find("| vrptw50_uniform | FGE | 4 |") != std::string::npos);
  const RgbImage png = decode_png(read_file(out + "/vrptw50_uniform/heatmap.png"), "heatmap.png");
  CHECK(png.width > 2 * 400);  // two panels side by side
  for (const char* label : {"PRE", "FGE"}) {
    const auto matrix = csv_rows(out + "/vrptw50_uniform/similarity_" + std::string(label) + ".csv");
    REQUIRE(matrix.size() == 51);  // header + one row per customer
    REQUIRE(matrix[0].size() == 52);
    CHECK(matrix[1][2].empty());   // row 0: the forced start
    CHECK(matrix[2][2].empty());   // row 1 column 0: visited
    CHECK(!matrix[2][3].empty());  // row 1 column 1: the customer it chose
  }
  const auto tours = csv_rows(out + "/vrptw50_uniform/tours.csv");
  REQUIRE(tours.size() == 3);
  CHECK(tours[1][2] == "1");  // the file index of --index 1
  const auto summary = csv_rows(out + "/similarity_summary.csv");
  REQUIRE(summary.size() == 3);
  CHECK(summary[0][6] == "unvisited_mean");
  CHECK(summary[1][4] == "4");

  // masks: the reference tours of the bundled slices, and a model's own tours.
  const std::string dm = std::string(NCO_TEST_DATA_DIR) + "/mvmoe/VRPTW/";
  const Result masks = run(analyze + " masks --data " + dm + "vrptw50_uniform.pkl --reference " + dm + "hgs_vrptw50_uniform.pkl" +
                           " --checkpoint " + dir.file("run_pre/model.pt") + " --num 5 --out " + dir.file("masks"));
  INFO(masks.output);
  REQUIRE(masks.code == 0);
  const auto table = csv_rows(dir.file("masks/masks.csv"));
  REQUIRE(table.size() == 3);
  CHECK(table[1][2] == "reference");
  CHECK(table[2][2] == "mtpomo-pre");
  CHECK(table[1][3] == "5");
  const auto hidden = parse_double(table[1][5]);
  REQUIRE(hidden);
  CHECK(*hidden > 0.0);
  CHECK(*hidden < 1.0);
  CHECK(read_file(dir.file("masks/masks.md")).find("| time_window |") != std::string::npos);

  // Bad input: one line naming the problem.
  check_error(run(analyze + " similarity --data " + data + " --out " + out), 2, "at least one --checkpoint");
  check_error(run(analyze + " similarity --checkpoint " + dir.file("run_pre/model.pt") + " --data " + data + " --index 99 --out " + out),
              2, "index 99");
  check_error(run(analyze + " similarity --checkpoint " + dir.file("run_pre/model.pt") + " --label a/b --data " + data + " --out " + out),
              2, "label 'a/b'");
  check_error(run(analyze + " masks --data " + data), 2, "no reference solutions");
}

TEST_CASE("nco-solve writes env-feasible references that nco-check reads, the same for any --jobs") {
  TempDir dir;
  const Result help = run(bin("nco-solve") + " --help");
  CHECK(help.code == 0);
  for (const char* opt : {"--data", "--variant", "--protocol", "--offset", "--num", "--time-limit", "--iterations", "--jobs",
                          "--seed", "--out", "--initial", "--reference", "--csv", "--method"}) {
    CHECK(help.output.find(opt) != std::string::npos);
  }
  const std::string tw = std::string(NCO_TEST_DATA_DIR) + "/mvmoe/VRPTW/";
  // SISR named (auto runs HGS here, whose 3000 offspring would take a minute per instance).
  const std::string solve = bin("nco-solve") + " --data " + tw + "vrptw50_uniform.pkl --num 4 --iterations 3000 --method sisr --reference " +
                            tw + "hgs_vrptw50_uniform.pkl";
  const Result a = run(solve + " --jobs 2 --out " + dir.file("a.pkl") + " --csv " + dir.file("a.csv"));
  INFO(a.output);
  REQUIRE(a.code == 0);
  CHECK(std::regex_search(a.output, std::regex("solved 4: mean cost [0-9.]+, [0-9.]+ s and 3000 iterations per instance, "
                                               "all feasible in the env; mean reference [0-9.]+, mean gap -?[0-9.]+ %")));
  CHECK(a.output.find("nco-solve: 4/4 solved") != std::string::npos);  // progress, on stderr
  REQUIRE(run(solve + " --jobs 1 --out " + dir.file("b.pkl")).code == 0);
  CHECK(read_file(dir.file("a.pkl")) == read_file(dir.file("b.pkl")));
  const Result check = run(bin("nco-check") + " --quiet --num 4 --data " + tw + "vrptw50_uniform.pkl --solutions " + dir.file("a.pkl"));
  CHECK(check.output.rfind("checked 4: 4 feasible, 0 infeasible", 0) == 0);
  const auto meta = parse_json_line(read_file(dir.file("a.pkl.meta.json")), "meta");
  CHECK(std::get<bool>(meta.at("deterministic")));
  CHECK(!std::get<bool>(meta.at("stopped_by_time_limit")));
  CHECK(json_number(meta, "iterations", 0) == 3000);
  CHECK(std::get<std::string>(meta.at("method")) == "sisr");
  CHECK(std::get<std::string>(meta.at("methods_used")) == "sisr");
  const std::string csv = read_file(dir.file("a.csv"));
  CHECK(csv.rfind("index,cost,seconds,iterations,routes,reference,gap_pct\n", 0) == 0);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 5);

  // A time-limited run says so; RouteFinder .npz references read back through nco-check.
  const std::string npz = dir.file("ovrpmbltw.npz");
  REQUIRE(run(bin("nco-gen") + " --protocol routefinder --variant OVRPMBLTW --size 20 --num 3 --seed 4 --out " + npz).code == 0);
  // On the CPU clock (what a busy machine's benchmark states), the budget is the solving thread's CPU seconds.
  const Result rf = run(bin("nco-solve") + " --data " + npz + " --time-limit 0.2 --clock cpu --out " + dir.file("refs.npz"));
  INFO(rf.output);
  REQUIRE(rf.code == 0);
  const auto rf_meta = parse_json_line(read_file(dir.file("refs.npz.meta.json")), "meta");
  CHECK(std::get<bool>(rf_meta.at("stopped_by_time_limit")));
  CHECK(!std::get<bool>(rf_meta.at("deterministic")));
  CHECK(std::get<std::string>(rf_meta.at("time_limit_clock")) == "cpu");
  CHECK(json_number(rf_meta, "mean_seconds_per_instance", 0) >= 0.2);
  const Result rf_check = run(bin("nco-check") + " --quiet --data " + npz + " --solutions " + dir.file("refs.npz"));
  CHECK(rf_check.output.rfind("checked 3: 3 feasible, 0 infeasible", 0) == 0);
  CHECK(std::get<std::string>(rf_meta.at("methods_used")) == "hgs");  // mixed backhauls with time windows, open, N = 20: HGS applies

  // RouteFinder's backhauls with a length limit: auto runs the genetic search, whose tours the env accepts.
  const std::string vrpbl = dir.file("vrpbl.npz");
  REQUIRE(run(bin("nco-gen") + " --protocol routefinder --variant VRPBL --size 20 --num 3 --seed 5 --out " + vrpbl).code == 0);
  REQUIRE(run(bin("nco-solve") + " --data " + vrpbl + " --iterations 100 --out " + dir.file("vrpbl_refs.npz")).code == 0);
  const auto b_meta = parse_json_line(read_file(dir.file("vrpbl_refs.npz.meta.json")), "meta");
  CHECK(std::get<std::string>(b_meta.at("methods_used")) == "hgs");
  const Result b_check = run(bin("nco-check") + " --quiet --data " + vrpbl + " --solutions " + dir.file("vrpbl_refs.npz"));
  CHECK(b_check.output.rfind("checked 3: 3 feasible, 0 infeasible", 0) == 0);

  // A slice's solutions hold only the slice: nco-check reads them with --solutions-start, and both
  // tools' CSVs index the instances as the data file does.
  REQUIRE(run(bin("nco-solve") + " --data " + npz + " --offset 1 --num 2 --iterations 200 --out " + dir.file("slice.npz") +
              " --csv " + dir.file("slice.csv")).code == 0);
  const Result slice = run(bin("nco-check") + " --quiet --data " + npz + " --solutions " + dir.file("slice.npz") +
                           " --offset 1 --num 2 --solutions-start 1 --csv " + dir.file("check_slice.csv"));
  INFO(slice.output);
  CHECK(slice.output.rfind("checked 2: 2 feasible, 0 infeasible", 0) == 0);
  const std::string slice_csv = read_file(dir.file("slice.csv")), check_csv = read_file(dir.file("check_slice.csv"));
  CHECK(slice_csv.find("\n1,") != std::string::npos);
  CHECK(slice_csv.find("\n2,") != std::string::npos);
  CHECK(check_csv.find("\n1,1,") != std::string::npos);
  CHECK(check_csv.find("\n2,1,") != std::string::npos);
  check_error(run(bin("nco-check") + " --quiet --data " + npz + " --solutions " + dir.file("slice.npz") + " --offset 0 --solutions-start 1"),
              2, "before --solutions-start 1");
}

TEST_CASE("nco-solve --initial never returns worse tours than it was given") {
  TempDir dir;
  const std::string cvrp = std::string(NCO_TEST_DATA_DIR) + "/mvmoe/CVRP/";
  const std::string refs = cvrp + "or_tools_200s_cvrp50_uniform.pkl";
  const Result r = run(bin("nco-solve") + " --data " + cvrp + "cvrp50_uniform.pkl --num 6 --iterations 300 --initial " + refs +
                       " --reference " + refs + " --out " + dir.file("x.pkl") + " --csv " + dir.file("x.csv"));
  INFO(r.output);
  REQUIRE(r.code == 0);
  const auto table = read_file(dir.file("x.csv"));
  int64_t rows = 0;
  for (const auto& line : split(table, '\n')) {
    if (line.empty() || line.rfind("index", 0) == 0) continue;
    ++rows;
    const double gap = std::stod(split(line, ',').back());
    CHECK(gap <= 1e-4);  // the env's float32 cost of the same tour may differ from the stored one in the last bits
  }
  CHECK(rows == 6);
  // CVRP: auto chose the genetic search, which refuses MVMoE's backhauls (they mix with the
  // deliveries under one signed load) by name.
  const auto meta = parse_json_line(read_file(dir.file("x.pkl.meta.json")), "meta");
  CHECK(std::get<std::string>(meta.at("methods_used")) == "hgs");
  const std::string vrpb = std::string(NCO_TEST_DATA_DIR) + "/mvmoe/VRPB/vrpb50_uniform.pkl";
  check_error(run(bin("nco-solve") + " --data " + vrpb + " --num 1 --iterations 10 --method hgs --out " + dir.file("y.pkl")), 2,
              "use the SISR method");
  // Time windows: auto runs HGS there too, and SISR when asked.
  const std::string tw = std::string(NCO_TEST_DATA_DIR) + "/mvmoe/VRPTW/vrptw50_uniform.pkl";
  for (const char* method : {"hgs", "auto", "sisr"}) {
    const Result solved = run(bin("nco-solve") + " --data " + tw + " --num 1 --iterations 20 --method " + method + " --out " +
                              dir.file("tw.pkl"));
    INFO(solved.output);
    REQUIRE(solved.code == 0);
    CHECK(solved.output.find("all feasible in the env") != std::string::npos);
    const auto used = parse_json_line(read_file(dir.file("tw.pkl.meta.json")), "meta");
    CHECK(std::get<std::string>(used.at("methods_used")) == (std::string(method) == "sisr" ? "sisr" : "hgs"));
  }
}

TEST_CASE("nco-solve refuses bad input with one line") {
  TempDir dir;
  const std::string data = std::string(NCO_TEST_DATA_DIR) + "/mvmoe/CVRP/cvrp50_uniform.pkl";
  check_error(run(bin("nco-solve") + " --data " + data + " --iterations 10 --out " + dir.file("x.txt")), 3, "x.txt");
  check_error(run(bin("nco-solve") + " --data " + data + " --num 2 --out " + dir.file("x.pkl")), 2,
              "needs an iteration budget or a time limit");
  check_error(run(bin("nco-solve") + " --data " + data + " --num 2 --iterations 10 --initial " + data + " --out " +
                  dir.file("x.pkl")),
              3, "cvrp50_uniform.pkl");
  const Result clock = run(bin("nco-solve") + " --data " + data + " --num 1 --time-limit 1 --clock gpu --out " + dir.file("x.pkl"));
  CHECK(clock.code != 0);
  CHECK(clock.output.find("--clock: gpu not in {wall,cpu}") != std::string::npos);
}

TEST_CASE("nco-eval counts the reference tours the env refuses and gives the gap over the accepted ones beside the gap over all") {
  // The bundled VRPB50 slice: OR-Tools references that load at the depot only what a route
  // delivers; nco-check finds 10 of the 20 infeasible under the env's backhaul rule.
  TempDir dir;
  const Result r = run(bin("nco-eval") + " --from official --backbone mtpomo --checkpoint " + std::string(NCO_SOURCE_DIR) +
                       "/tests/golden/mtpomo/checkpoint_official.pt --data " + kSlice + "vrpb50_uniform.pkl --reference " + kSlice +
                       "or_tools_200s_vrpb50_uniform.pkl --threads 1 --out " + dir.file("s.csv") + " --per-instance " + dir.file("i.csv"));
  INFO(r.output);
  REQUIRE(r.code == 0);
  const CsvTable summary = read_csv(dir.file("s.csv")), instances = read_csv(dir.file("i.csv"));
  REQUIRE(summary.rows() == 1);
  CHECK(summary.row(0)[summary.column("ref_refused")] == "10");
  // Recomputed from the per-instance rows: all gaps, and those whose reference the env accepts.
  double all = 0, accepted = 0;
  int64_t n_accepted = 0, refused = 0;
  for (std::size_t i = 0; i < instances.rows(); ++i) {
    const double gap = *parse_double(instances.row(i)[instances.column("gap_pct")]);
    all += gap;
    if (instances.row(i)[instances.column("ref_refused")] == "1") {
      ++refused;
    } else {
      accepted += gap;
      ++n_accepted;
    }
  }
  CHECK(refused == 10);
  CHECK(*parse_double(summary.row(0)[summary.column("gap_pct")]) == Approx(all / 20).epsilon(1e-12));
  CHECK(*parse_double(summary.row(0)[summary.column("gap_accepted_pct")]) == Approx(accepted / n_accepted).epsilon(1e-12));
  CHECK(r.output.find("refused") != std::string::npos);
}

TEST_CASE("nco-eval on the bundled RouteFinder slices against PyVRP: refused references counted, both gaps as recomputed") {
  // A tiny RF-TE trained here (any weights do: the test is about the counting), evaluated on the
  // bundled N = 50 slices whose PyVRP tours the RouteFinder rules refuse 5, 1, 5 and 0 times (exact
  // capacity fits that float32 overshoots; a window missed by a hair).
  TempDir dir;
  const Result train = run(bin("nco-train") + " --config " + std::string(NCO_SOURCE_DIR) + "/configs/cpu/routefinder_carm.yaml run.dir=" +
                           dir.file("rf") + " env.size=10 train.epochs=1 train.instances_per_epoch=32 train.batch_size=16 train.validate_every=0");
  INFO(train.output);
  REQUIRE(train.code == 0);
  const std::string rf = std::string(NCO_TEST_DATA_DIR) + "/routefinder/";
  std::string args;
  for (const char* v : {"cvrp", "vrptw", "vrpl", "ovrpmbltw"}) {
    args += " --data " + rf + v + "/test/50.npz --reference " + rf + v + "/test/50_sol_pyvrp.npz";
  }
  const Result r = run(bin("nco-eval") + " --checkpoint " + dir.file("rf/model.pt") + args + " --threads 1 --out " + dir.file("s.csv") +
                       " --per-instance " + dir.file("i.csv"));
  INFO(r.output);
  REQUIRE(r.code == 0);
  const CsvTable summary = read_csv(dir.file("s.csv")), instances = read_csv(dir.file("i.csv"));
  REQUIRE(summary.rows() == 4);
  std::map<std::string, std::vector<std::pair<double, bool>>> per_dataset;  // gap, refused
  for (std::size_t i = 0; i < instances.rows(); ++i) {
    per_dataset[instances.row(i)[instances.column("dataset")]].push_back(
        {*parse_double(instances.row(i)[instances.column("gap_pct")]), instances.row(i)[instances.column("ref_refused")] == "1"});
  }
  std::vector<int64_t> refused_counts;
  for (std::size_t d = 0; d < summary.rows(); ++d) {
    const auto& rows = per_dataset.at(summary.row(d)[summary.column("dataset")]);
    REQUIRE(rows.size() == 20);
    double all = 0, accepted = 0;
    int64_t refused = 0;
    for (const auto& [gap, is_refused] : rows) {
      all += gap;
      if (is_refused) ++refused;
      else accepted += gap;
    }
    refused_counts.push_back(refused);
    CHECK(std::stoll(summary.row(d)[summary.column("ref_refused")]) == refused);
    CHECK(*parse_double(summary.row(d)[summary.column("gap_pct")]) == Approx(all / 20).epsilon(1e-12));
    CHECK(*parse_double(summary.row(d)[summary.column("gap_accepted_pct")]) == Approx(accepted / (20 - refused)).epsilon(1e-12));
  }
  // The same counts nco-check gives for these slices (and the official env for these tours).
  CHECK(refused_counts == std::vector<int64_t>{5, 1, 5, 0});
  std::vector<std::string> names;
  for (std::size_t d = 0; d < summary.rows(); ++d) names.push_back(summary.row(d)[summary.column("dataset")]);
  CHECK(names == std::vector<std::string>{"CVRP50", "VRPTW50", "VRPL50", "OVRPMBLTW50"});
  CHECK(summary.row(0)[summary.column("ref_name")] == "pyvrp");
}

TEST_CASE("nco-import --to official: the CPU RF-TE config exports at the official SwiGLU width, another width is refused by key") {
  TempDir dir;
  const std::string train = bin("nco-train") + " --config " + std::string(NCO_SOURCE_DIR) +
                            "/configs/cpu/routefinder_carm.yaml model.strategy=pre env.size=10 train.epochs=1 "
                            "train.instances_per_epoch=32 train.batch_size=16 train.validate_every=0";
  REQUIRE(run(train + " run.dir=" + dir.file("ok")).code == 0);
  const Result ok = run(bin("nco-import") + " --to official --checkpoint " + dir.file("ok/model.pt") + " --out " + dir.file("rf.pt"));
  INFO(ok.output);
  CHECK(ok.code == 0);
  // Read back through the official-layout importer: the shapes the official class builds at d = 64.
  const Result back = run(bin("nco-import") + " --from official --backbone routefinder --describe --checkpoint " + dir.file("rf.pt"));
  INFO(back.output);
  CHECK(back.code == 0);
  CHECK(back.output.find("ffn (nco::model::SwiGluImpl)  49152 parameters") != std::string::npos);  // 3 x 256 x 64
  REQUIRE(run(train + " model.ff_hidden=128 run.dir=" + dir.file("narrow")).code == 0);
  check_error(run(bin("nco-import") + " --to official --checkpoint " + dir.file("narrow/model.pt") + " --out " + dir.file("x.pt")), 2,
              "model.ff_hidden is 128, but the official routefinder class derives its SwiGLU width from the embedding size: 256");
}

TEST_CASE("nco-eval --improve adds the improved columns, --decode sampling samples") {
  TempDir dir;
  const std::string cvrp = std::string(NCO_TEST_DATA_DIR) + "/mvmoe/CVRP/";
  const std::string eval = bin("nco-eval") + " --from official --backbone mtpomo --checkpoint " + std::string(NCO_TEST_DATA_DIR) +
                           "/../golden/mtpomo/checkpoint_official.pt --data " + cvrp + "cvrp50_uniform.pkl --reference " + cvrp +
                           "hgs_cvrp50_uniform.pkl --num 4";
  const Result help = run(bin("nco-eval") + " --help");
  for (const char* opt : {"--decode", "--samples", "--temperature", "--improve", "--improve-iterations", "--improve-method"}) {
    CHECK(help.output.find(opt) != std::string::npos);
  }
  const Result r = run(eval + " --improve-iterations 200 --out " + dir.file("s.csv") + " --per-instance " + dir.file("i.csv"));
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK(r.output.find("improved gap%") != std::string::npos);
  const std::string summary = read_file(dir.file("s.csv"));
  CHECK(summary.find(",ref_missing,ref_refused,gap_accepted_pct,obj_improved,gap_improved_pct\n") != std::string::npos);
  CHECK(read_file(dir.file("i.csv")).rfind("dataset,index,obj,ref_obj,gap_pct,obj_noaug,gap_noaug_pct,ref_refused,obj_improved,gap_improved_pct\n", 0) == 0);
  const Result s = run(eval + " --decode sampling --samples 2 --temperature 0.5 --aug 1 --out " + dir.file("t.csv"));
  INFO(s.output);
  REQUIRE(s.code == 0);
  CHECK(read_file(dir.file("t.csv")).find("obj_improved") == std::string::npos);
  check_error(run(eval + " --decode sampling --temperature 0"), 2, "eval.temperature");
}

TEST_CASE("scripts/make_references.sh gives the generated suites nco-solve references") {
  TempDir dir;
  const std::string script = "NCO_BIN=" + std::string(NCO_BIN_DIR) + " " + std::string(NCO_SOURCE_DIR) + "/scripts/make_references.sh --root " +
                             dir.path();
  const Result large = run(script + " --suite large --sizes 200 --variants 'CVRP VRPB' --num 3 --iterations 100");
  INFO(large.output);
  REQUIRE(large.code == 0);
  const Result rf = run(script + " --suite routefinder50-generated --variants VRPMBTW --num 2 --iterations 100");
  INFO(rf.output);
  REQUIRE(rf.code == 0);
  const Result listed = run(bin("nco-eval") + " --list-datasets large data.root=" + dir.path());
  INFO(listed.output);
  REQUIRE(listed.code == 0);
  const std::string g = dir.path() + "/generated/large/";
  CHECK(listed.output.find("CVRP200\tCVRP\t0\t0\t" + g + "cvrp200.pkl\t" + g + "nco_sisr_cvrp200.pkl\n") != std::string::npos);
  CHECK(listed.output.find("VRPB200\tVRPB\t0\t0\t" + g + "vrpb200.pkl\t" + g + "nco_sisr_vrpb200.pkl\n") != std::string::npos);
  CHECK(listed.output.find("VRPL200\tVRPL\t200\t50\t-\t-\n") != std::string::npos);  // not made: still generated
  const Result check = run(bin("nco-check") + " --quiet --data " + g + "vrpb200.pkl --solutions " + g + "nco_sisr_vrpb200.pkl");
  CHECK(check.output.rfind("checked 3: 3 feasible, 0 infeasible", 0) == 0);
  const Result rf_listed = run(bin("nco-eval") + " --list-datasets routefinder50-generated data.root=" + dir.path());
  CHECK(rf_listed.output.find("VRPMBTW50\tVRPMBTW\t0\t0\t") != std::string::npos);
  CHECK(rf_listed.output.find("VRPMBL50\tVRPMBL\t50\t0\t-\t-\n") != std::string::npos);
  const Result again = run(script + " --suite large --sizes 200 --variants CVRP --num 3 --iterations 100");
  CHECK(again.output.find("exists: " + g + "nco_sisr_cvrp200.pkl") != std::string::npos);
}

TEST_CASE("nco-solve solves a CVRPLib instance into a .sol that reads back as its reference") {
  TempDir dir;
  const std::string x = std::string(NCO_TEST_DATA_DIR) + "/cvrplib/X-n101-k25";
  const Result r = run(bin("nco-solve") + " --data " + x + ".vrp --reference " + x + ".sol --iterations 1000 --out " +
                       dir.file("x.sol") + " --csv " + dir.file("x.csv"));
  INFO(r.output);
  REQUIRE(r.code == 0);
  std::smatch m;
  REQUIRE(std::regex_search(r.output, m, std::regex("mean cost ([0-9.]+),.*mean reference ([0-9.]+), mean gap (-?[0-9.]+) %")));
  const double cost = std::stod(m[1]), bks = std::stod(m[2]), gap = std::stod(m[3]);
  CHECK(bks == 27591);                      // the best-known cost, in file units
  CHECK(cost == std::round(cost));          // every edge rounded, as the BKS counts them
  CHECK(gap >= 0.0);
  CHECK(gap < 5.0);
  // The .sol is a reference the readers take: its stated cost is the one the env replays.
  const auto bench = read_cvrplib(x + ".vrp", dir.file("x.sol"), Protocol::Mvmoe);
  REQUIRE(bench.references);
  CHECK(bench.references->costs.front() == cost);
  check_error(run(bin("nco-solve") + " --data " + x + ".vrp --iterations 10 --out " + dir.file("x.pkl")), 2, ".sol");
}
