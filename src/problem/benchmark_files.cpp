#include "problem/benchmark_files.h"

#include <algorithm>
#include <cmath>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "io/solomon.h"
#include "io/vrplib.h"

namespace nco {

namespace {

constexpr double kCvrplibScale = 1000.0;

SolutionSet one_solution(const io::VrplibSolution& sol, const std::string& path, int64_t customers) {
  if (!sol.cost) throw DataError(path + ": the solution has no 'Cost' line");
  SolutionSet out;
  out.source = path;
  out.costs.push_back(*sol.cost);
  std::vector<int64_t> tour;
  for (const auto& route : sol.routes) {
    if (!tour.empty()) tour.push_back(0);
    for (const int64_t c : route) {
      if (c < 1 || c > customers) {
        throw DataError(path + ": customer " + std::to_string(c) + " out of range 1.." + std::to_string(customers));
      }
      tour.push_back(c);
    }
  }
  out.tours.push_back(std::move(tour));
  return out;
}

// One instance of `n` customers whose costs are reported x `scale`, rounded per edge at that scale.
BenchmarkSet single_instance(Protocol protocol, int64_t n, const std::string& path, double scale) {
  BenchmarkSet out;
  out.cost_scale = scale;
  out.cost_rounding_scale = scale;
  out.instances = InstanceSet::neutral(protocol, 1, n);
  out.instances.source = path;
  return out;
}

void finish(BenchmarkSet& out, const std::string& solution) {
  out.instances.validate();
  if (!solution.empty()) {
    out.references = one_solution(io::parse_vrplib_solution(read_file(solution), solution), solution, out.instances.size);
  }
}

}  // namespace

BenchmarkSet read_cvrplib(const std::string& path, const std::string& solution, Protocol protocol) {
  const io::VrplibInstance vrp = io::parse_vrplib(read_file(path), path);
  if (vrp.service_time) throw DataError(path + ": SERVICE_TIME is not supported (no protocol has service times without time windows)");
  const int64_t n = vrp.num_customers();
  BenchmarkSet out = single_instance(protocol, n, path, kCvrplibScale);
  InstanceSet& s = out.instances;
  s.variants[0].limit = vrp.distance_limit.has_value();
  for (int64_t j = 0; j <= n; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    s.locs[2 * ju] = static_cast<float>(vrp.coords[ju][0] / kCvrplibScale);
    s.locs[2 * ju + 1] = static_cast<float>(vrp.coords[ju][1] / kCvrplibScale);
    s.linehaul[ju] = static_cast<float>(vrp.demands[ju]);
  }
  s.capacity[0] = static_cast<float>(vrp.capacity);
  if (vrp.distance_limit) s.route_limit[0] = static_cast<float>(*vrp.distance_limit / kCvrplibScale);
  finish(out, solution);
  return out;
}

BenchmarkSet read_solomon(const std::string& path, const std::string& solution, Protocol protocol) {
  const io::SolomonInstance sol = io::parse_solomon(read_file(path), path);
  const int64_t n = static_cast<int64_t>(sol.nodes.size()) - 1;
  double max_coord = 0.0;
  for (const auto& node : sol.nodes) max_coord = std::max({max_coord, node.x, node.y});
  const double depot_due = sol.nodes[0].due;
  const double scaler = std::max(max_coord, depot_due / 3.0);
  if (!(scaler > 0.0)) throw DataError(path + ": every coordinate and the depot's due date are 0; nothing to scale by");

  BenchmarkSet out = single_instance(protocol, n, path, scaler);
  InstanceSet& s = out.instances;
  s.variants[0].tw = true;
  for (int64_t j = 0; j <= n; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    const io::SolomonNode& node = sol.nodes[ju];
    s.locs[2 * ju] = static_cast<float>(node.x / scaler);
    s.locs[2 * ju + 1] = static_cast<float>(node.y / scaler);
    s.linehaul[ju] = static_cast<float>(j == 0 ? 0.0 : node.demand);
    s.tw_start[ju] = static_cast<float>(node.ready / scaler);
    s.tw_end[ju] = static_cast<float>(node.due / scaler);
    s.service[ju] = static_cast<float>(j == 0 ? 0.0 : node.service / scaler);
  }
  s.capacity[0] = static_cast<float>(sol.capacity);
  finish(out, solution);
  return out;
}

bool is_lkh_text(const std::string& path) { return starts_with(trim(read_file(path)), "depot,"); }

namespace {

// The tour of one LKH record: customers in `order`, a new route wherever `flag` is 1.
std::vector<int64_t> lkh_tour(const std::vector<int64_t>& order, const std::vector<int64_t>& flag, const std::string& where) {
  const auto n = static_cast<int64_t>(order.size());
  std::vector<int64_t> tour;
  std::vector<bool> seen(static_cast<std::size_t>(n + 1), false);
  for (int64_t k = 0; k < n; ++k) {
    const int64_t c = order[static_cast<std::size_t>(k)];
    if (c < 1 || c > n || seen[static_cast<std::size_t>(c)]) {
      throw DataError(where + ": node_flag order is not a permutation of 1.." + std::to_string(n) + " (entry " +
                      std::to_string(k + 1) + " = " + std::to_string(c) + ")");
    }
    seen[static_cast<std::size_t>(c)] = true;
    if (flag[static_cast<std::size_t>(k)] == 1 && !tour.empty()) tour.push_back(0);
    tour.push_back(c);
  }
  return tour;
}

// CVRP instances of `size` customers from the records' coordinates (depot first), demands and capacities.
InstanceSet lkh_instances(Protocol protocol, int64_t size, const std::vector<std::vector<double>>& coords,
                          const std::vector<std::vector<double>>& demands, const std::vector<double>& capacities) {
  InstanceSet s = InstanceSet::neutral(protocol, static_cast<int64_t>(coords.size()), size);
  for (int64_t b = 0; b < s.num; ++b) {
    const auto bu = static_cast<std::size_t>(b);
    s.capacity[bu] = static_cast<float>(capacities[bu]);
    for (int64_t j = 0; j <= size; ++j) {
      const auto ju = static_cast<std::size_t>(j);
      const std::size_t node = s.node_index(b, j);
      s.locs[2 * node] = static_cast<float>(coords[bu][2 * ju]);
      s.locs[2 * node + 1] = static_cast<float>(coords[bu][2 * ju + 1]);
      s.linehaul[node] = j == 0 ? 0.0f : static_cast<float>(demands[bu][ju - 1]);
    }
  }
  return s;
}

}  // namespace

BenchmarkSet read_lkh_text(const std::string& path, Protocol protocol) {
  const std::string text = read_file(path);
  std::vector<std::string> lines;
  for (auto& line : split(text, '\n')) {
    if (!trim(line).empty()) lines.push_back(std::string(trim(line)));
  }
  if (lines.empty()) throw DataError(path + ": no instances");

  BenchmarkSet out;
  SolutionSet refs;
  refs.source = path;
  int64_t size = -1;
  std::vector<std::vector<double>> coords, demands;
  std::vector<double> capacities;
  for (std::size_t li = 0; li < lines.size(); ++li) {
    const std::string where = path + ":" + std::to_string(li + 1);
    const auto tok = split(lines[li], ',');
    std::size_t i = 0;
    auto expect = [&](const char* word) {
      if (i >= tok.size() || std::string(trim(tok[i])) != word) {
        throw DataError(where + ": expected '" + word + "' at token " + std::to_string(i + 1) +
                        (i < tok.size() ? ", found '" + std::string(trim(tok[i])) + "'" : ", found the end of the line"));
      }
      ++i;
    };
    auto number = [&](const char* what) {
      const auto v = i < tok.size() ? parse_double(tok[i]) : std::nullopt;
      if (!v || !std::isfinite(*v)) {
        throw DataError(where + ": bad " + std::string(what) + " at token " + std::to_string(i + 1) +
                        (i < tok.size() ? " ('" + std::string(trim(tok[i])) + "')" : " (the line ends early)"));
      }
      ++i;
      return *v;
    };
    expect("depot");
    std::vector<double> xy{number("depot x"), number("depot y")};
    expect("customer");
    while (i < tok.size() && std::string(trim(tok[i])) != "capacity") xy.push_back(number("coordinate"));
    if (i == tok.size()) throw DataError(where + ": the line ends before 'capacity' (a truncated file?)");
    if (xy.size() % 2 != 0 || xy.size() < 4) throw DataError(where + ": the customer coordinates are not x,y pairs");
    const auto n = static_cast<int64_t>(xy.size() / 2) - 1;
    if (size >= 0 && n != size) {
      throw DataError(where + ": " + std::to_string(n) + " customers, but the lines above have " + std::to_string(size));
    }
    size = n;
    expect("capacity");
    capacities.push_back(number("capacity"));
    expect("demand");
    std::vector<double> d;
    for (int64_t k = 0; k < n; ++k) d.push_back(number("demand"));
    expect("cost");
    refs.costs.push_back(number("cost"));
    expect("node_flag");
    std::vector<int64_t> order(static_cast<std::size_t>(n)), flag(static_cast<std::size_t>(n));
    for (auto& o : order) o = static_cast<int64_t>(number("node_flag order"));
    for (auto& f : flag) f = static_cast<int64_t>(number("node_flag flag"));
    if (i != tok.size()) throw DataError(where + ": " + std::to_string(tok.size() - i) + " tokens after the node flags");
    refs.tours.push_back(lkh_tour(order, flag, where));
    coords.push_back(std::move(xy));
    demands.push_back(std::move(d));
  }

  out.instances = lkh_instances(protocol, size, coords, demands, capacities);
  out.instances.source = path;
  out.instances.validate();
  out.references = std::move(refs);
  return out;
}

}  // namespace nco
