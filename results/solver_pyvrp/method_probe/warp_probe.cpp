// Of the PyVRP tours the env accepts, how many have time warp > 0 in HGS's double arithmetic?
// (The hypothesis tested: HGS counts any warp in double as infeasible, so tours that the float32
// judge accepts by its rounding would stay out of its reach.) Not part of the project's build;
// built against a Release build folder of the project (commit d2510da):
//   cd build && c++ -O1 -std=c++17 -I../src -isystem /usr/include/torch/csrc/api/include \
//     ../results/solver_pyvrp/method_probe/warp_probe.cpp -o /tmp/warp_probe libnco_solver.a \
//     libnco_problem.a libnco_io.a libnco_runtime.a libnco_core.a -lz -lyaml-cpp -ltorch -ltorch_cpu \
//     -lc10 -lspdlog -lfmt -lpthread
//   /tmp/warp_probe DATA.npz DATA_sol_pyvrp.npz OFFSET NUM
// Output of instances 900-999 of the 24 time-window files: warp_probe.txt.
#include <cstdio>
#include <algorithm>
#include "problem/instance_files.h"
#include "solver/hgs_individual.h"
#include "solver/route_rules.h"
using namespace nco;
using namespace nco::solver;
int main(int argc, char** argv) {
  InstanceFileOptions o; o.reference = argv[2]; o.offset = std::atoll(argv[3]); o.num = std::atoll(argv[4]);
  InstanceFile f = read_instance_file(argv[1], o);
  int accepted = 0, warped = 0, refused = 0; double maxw = 0;
  for (int64_t i = 0; i < f.instances.num; ++i) {
    Problem p = Problem::from_set(f.instances, i);
    HgsData data(p, HgsParameters{});
    const auto& t = f.references->tours[static_cast<size_t>(i)];
    std::vector<int> tour(t.begin(), t.end());
    if (!tour_feasible(p, tour)) { ++refused; continue; }
    ++accepted;
    double w = 0; std::vector<int> r;
    tour.push_back(0);
    for (int c : tour) { if (c == 0) { if (!r.empty()) w += data.warp_of(r); r.clear(); } else r.push_back(c); }
    if (w > 0) { ++warped; maxw = std::max(maxw, w); std::printf("  instance %lld: double warp %.3g\n", (long long)(o.offset + i), w); }
  }
  std::printf("%s: %d accepted, %d with double warp > 0 (max %.3g), %d refused\n", argv[1], accepted, warped, maxw, refused);
}
