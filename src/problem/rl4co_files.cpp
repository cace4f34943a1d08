#include "problem/rl4co_files.h"

#include <cmath>

#include "core/error.h"
#include "core/strings.h"

namespace nco {

namespace {

std::string shape_text(const std::vector<int64_t>& shape) {
  std::vector<std::string> parts;
  for (auto d : shape) parts.push_back(std::to_string(d));
  return "[" + join(parts, ", ") + "]";
}

// The array `name` as doubles, checked to have `shape` (a -1 entry matches anything; a trailing
// 1 may be absent, since RL4CO files write [I, 1] and [I] interchangeably for per-instance scalars).
std::vector<double> get(const io::NpzFile& f, const std::string& name, std::vector<int64_t> shape) {
  const io::NpyArray a = f.get(name);
  bool ok = a.shape.size() == shape.size();
  if (!ok && shape.size() == 2 && shape[1] == 1 && a.shape.size() == 1) {
    shape.pop_back();
    ok = true;
  }
  for (std::size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || shape[i] == a.shape[i];
  if (!ok) {
    throw DataError(f.context() + ": array '" + name + "' has shape " + shape_text(a.shape) + ", expected " +
                    shape_text(shape));
  }
  return a.as_doubles();
}

}  // namespace

InstanceSet read_rl4co_instances(const io::NpzFile& f, Protocol protocol) {
  const io::NpyArray locs_array = f.get("locs");
  if (locs_array.shape.size() != 3 || locs_array.shape[2] != 2 || locs_array.shape[1] < 2) {
    throw DataError(f.context() + ": array 'locs' has shape " + shape_text(locs_array.shape) + ", expected [I, N+1, 2]");
  }
  const int64_t num = locs_array.shape[0], nodes = locs_array.shape[1], n = nodes - 1;
  if (num == 0) throw DataError(f.context() + ": the file holds no instances");
  InstanceSet set = InstanceSet::neutral(protocol, num, n);
  set.source = f.context();

  const auto locs = locs_array.as_doubles();
  for (std::size_t k = 0; k < locs.size(); ++k) set.locs[k] = static_cast<float>(locs[k]);
  const auto linehaul = get(f, "demand_linehaul", {num, n});
  const bool has_b = f.has("demand_backhaul");
  const auto backhaul = has_b ? get(f, "demand_backhaul", {num, n}) : std::vector<double>();
  const auto bh_class = f.has("backhaul_class") ? get(f, "backhaul_class", {num, 1}) : std::vector<double>(num, 1.0);
  const auto capacity = f.has("vehicle_capacity") ? get(f, "vehicle_capacity", {num, 1}) : std::vector<double>(num, 1.0);
  const auto open = f.has("open_route") ? get(f, "open_route", {num, 1}) : std::vector<double>(num, 0.0);
  const bool has_tw = f.has("time_windows");
  const auto tw = has_tw ? get(f, "time_windows", {num, nodes, 2}) : std::vector<double>();
  const auto service = has_tw ? get(f, "service_time", {num, nodes}) : std::vector<double>();
  const auto limit = f.has("distance_limit") ? get(f, "distance_limit", {num, 1}) : std::vector<double>(num, INFINITY);
  if (f.has("speed")) {
    for (double s : get(f, "speed", {num, 1})) {
      if (s != 1.0) throw DataError(f.context() + ": speed " + format_double(s) + " is not supported (only 1)");
    }
  }

  for (int64_t i = 0; i < num; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    Variant& v = set.variants[ui];
    v.open = open[ui] != 0;
    v.backhaul = has_b;
    if (has_b && bh_class[ui] != 1.0 && bh_class[ui] != 2.0) {
      throw DataError(f.context() + ": record " + std::to_string(i) + ": backhaul_class " + format_double(bh_class[ui]) +
                      " is neither 1 (B) nor 2 (MB)");
    }
    v.mixed = has_b && bh_class[ui] == 2.0;
    v.limit = std::isfinite(limit[ui]);
    v.tw = has_tw;
    require_variant_in(v, protocol);
    set.capacity[ui] = static_cast<float>(capacity[ui]);
    set.route_limit[ui] = static_cast<float>(limit[ui]);
    for (int64_t j = 0; j < n; ++j) {
      const std::size_t k = set.node_index(i, j + 1);
      set.linehaul[k] = static_cast<float>(linehaul[static_cast<std::size_t>(i * n + j)]);
      if (has_b) set.backhaul[k] = static_cast<float>(backhaul[static_cast<std::size_t>(i * n + j)]);
    }
    if (has_tw) {
      for (int64_t j = 0; j < nodes; ++j) {
        const std::size_t k = set.node_index(i, j);
        set.tw_start[k] = static_cast<float>(tw[2 * k]);
        set.tw_end[k] = static_cast<float>(tw[2 * k + 1]);
        set.service[k] = static_cast<float>(service[k]);
      }
    }
  }
  set.validate();
  return set;
}

std::string write_rl4co_instances(const InstanceSet& set) {
  if (set.num == 0) throw Error("no instances to write");
  const int64_t num = set.num, n = set.size, nodes = set.nodes();
  bool any_b = false, any_o = false, any_l = false, any_tw = false;
  for (const auto& v : set.variants) {
    any_b |= v.backhaul;
    any_o |= v.open;
    any_l |= v.limit;
    any_tw |= v.tw;
  }
  // Demands are stored divided by the capacity (float32, as RL4CO's generator scales them).
  auto per_customer = [&](const std::vector<float>& src) {
    std::vector<float> out(static_cast<std::size_t>(num * n));
    for (int64_t i = 0; i < num; ++i) {
      for (int64_t j = 0; j < n; ++j) out[static_cast<std::size_t>(i * n + j)] = src[set.node_index(i, j + 1)] / set.capacity[static_cast<std::size_t>(i)];
    }
    return out;
  };
  std::vector<std::pair<std::string, io::NpyArray>> arrays;
  arrays.emplace_back("locs", io::NpyArray::from_floats(set.locs, {num, nodes, 2}));
  arrays.emplace_back("demand_linehaul", io::NpyArray::from_floats(per_customer(set.linehaul), {num, n}));
  arrays.emplace_back("vehicle_capacity", io::NpyArray::from_floats(std::vector<float>(num, 1.0f), {num, 1}));
  arrays.emplace_back("speed", io::NpyArray::from_floats(std::vector<float>(num, 1.0f), {num, 1}));
  if (any_b) {
    arrays.emplace_back("demand_backhaul", io::NpyArray::from_floats(per_customer(set.backhaul), {num, n}));
    std::vector<float> cls;
    for (const auto& v : set.variants) cls.push_back(v.mixed ? 2.0f : 1.0f);
    arrays.emplace_back("backhaul_class", io::NpyArray::from_floats(cls, {num, 1}));
  }
  if (any_o) {
    std::vector<uint8_t> open;
    for (const auto& v : set.variants) open.push_back(v.open);
    arrays.emplace_back("open_route", io::NpyArray::from_bools(open, {num, 1}));
  }
  if (any_tw) {
    std::vector<float> tw(static_cast<std::size_t>(num * nodes * 2));
    for (std::size_t k = 0; k < set.tw_start.size(); ++k) {
      tw[2 * k] = set.tw_start[k];
      tw[2 * k + 1] = set.tw_end[k];
    }
    arrays.emplace_back("time_windows", io::NpyArray::from_floats(tw, {num, nodes, 2}));
    arrays.emplace_back("service_time", io::NpyArray::from_floats(set.service, {num, nodes}));
  }
  if (any_l) arrays.emplace_back("distance_limit", io::NpyArray::from_floats(set.route_limit, {num, 1}));
  return io::write_npz(arrays);
}

SolutionSet read_rl4co_solutions(const io::NpzFile& f) {
  const io::NpyArray actions = f.get("actions");
  if (actions.shape.size() != 2) {
    throw DataError(f.context() + ": array 'actions' has shape " + shape_text(actions.shape) + ", expected [I, L]");
  }
  const int64_t num = actions.shape[0], len = actions.shape[1];
  const auto costs = get(f, "costs", {num});
  std::vector<int64_t> flat;
  try {
    flat = actions.as_ints();
  } catch (const DataError& e) {
    throw DataError(f.context() + ": array 'actions': " + e.what());
  }
  SolutionSet out;
  out.source = f.context();
  for (int64_t i = 0; i < num; ++i) {
    out.costs.push_back(std::abs(costs[static_cast<std::size_t>(i)]));
    out.tours.push_back(canonical_tour(std::vector<int64_t>(flat.begin() + i * len, flat.begin() + (i + 1) * len)));
  }
  return out;
}

std::string write_rl4co_solutions(const SolutionSet& set) {
  if (set.num() == 0) throw Error("no solutions to write");
  std::vector<std::vector<int64_t>> rows;
  std::size_t width = 1;
  for (const auto& tour : set.tours) {
    std::vector<int64_t> row{0};
    for (const int64_t node : canonical_tour(tour)) row.push_back(node);
    width = std::max(width, row.size());
    rows.push_back(std::move(row));
  }
  std::vector<int64_t> actions(rows.size() * width, 0);
  for (std::size_t i = 0; i < rows.size(); ++i) std::copy(rows[i].begin(), rows[i].end(), actions.begin() + static_cast<std::ptrdiff_t>(i * width));
  std::vector<float> costs;
  for (const double c : set.costs) costs.push_back(-static_cast<float>(c));
  const auto num = static_cast<int64_t>(rows.size());
  return io::write_npz({{"actions", io::NpyArray::from_ints(actions, {num, static_cast<int64_t>(width)})},
                        {"costs", io::NpyArray::from_floats(costs, {num})}});
}

}  // namespace nco
