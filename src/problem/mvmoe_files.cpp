#include "problem/mvmoe_files.h"

#include "core/error.h"
#include "io/pickle.h"

namespace nco {

namespace pk = io::pickle;

namespace {

std::size_t fields_of(const Variant& v) { return 4 + (v.limit ? 1 : 0) + (v.tw ? 3 : 0); }

std::string layout_hint(std::size_t n) {
  switch (n) {
    case 4: return "layout A (CVRP, OVRP, VRPB, OVRPB)";
    case 5: return "layout B (variants with L)";
    case 7: return "layout C (variants with TW)";
    case 8: return "layout D (variants with L and TW)";
    default: return "no known layout";
  }
}

void read_xy(const pk::Value& v, const std::string& where, float* out) {
  const auto& xy = pk::sequence(v, 2, where);
  out[0] = static_cast<float>(pk::number(*xy[0], where + " x"));
  out[1] = static_cast<float>(pk::number(*xy[1], where + " y"));
}

std::vector<float> read_numbers(const pk::Value& v, std::size_t n, const std::string& where) {
  const auto& items = pk::sequence(v, n, where);
  std::vector<float> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<float>(pk::number(*items[i], where + "[" + std::to_string(i) + "]"));
  return out;
}

}  // namespace

InstanceSet read_mvmoe_instances(std::string_view bytes, const std::string& source, const Variant& variant) {
  require_variant_in(variant, Protocol::Mvmoe);
  const pk::Document doc = pk::Document::parse(bytes, source);
  const auto& records = pk::sequence(doc.root(), source + ": top level");
  if (records.empty()) throw DataError(source + ": the file holds no instances");
  const std::size_t expected_fields = fields_of(variant);

  const std::string first = source + ": record 0";
  const auto& first_fields = pk::sequence(*records[0], first);
  if (first_fields.size() != expected_fields) {
    throw DataError(first + " has " + std::to_string(first_fields.size()) + " fields, " + layout_hint(first_fields.size()) +
                    ", but variant " + variant.name() + " has " + std::to_string(expected_fields) + ", " +
                    layout_hint(expected_fields) + "; pass the right --variant");
  }
  const auto size = static_cast<int64_t>(pk::sequence(*first_fields[1], first + ", node_xy").size());
  if (size < 1) throw DataError(first + ": no customers");

  InstanceSet set = InstanceSet::neutral(Protocol::Mvmoe, static_cast<int64_t>(records.size()), size);
  set.source = source;
  const auto n = static_cast<std::size_t>(size);
  for (std::size_t r = 0; r < records.size(); ++r) {
    const std::string where = source + ": record " + std::to_string(r);
    const auto& f = pk::sequence(*records[r], expected_fields, where);
    const auto i = static_cast<int64_t>(r);
    set.variants[r] = variant;

    // depot_xy is [[x, y]] in the official files; a bare [x, y] is accepted too.
    const auto& depot = pk::sequence(*f[0], where + ", depot_xy");
    read_xy(depot.size() == 1 ? *depot[0] : *f[0], where + ", depot_xy", &set.locs[set.node_index(i, 0) * 2]);
    const auto& nodes = pk::sequence(*f[1], n, where + ", node_xy");
    for (std::size_t j = 0; j < n; ++j) {
      read_xy(*nodes[j], where + ", node_xy[" + std::to_string(j) + "]", &set.locs[set.node_index(i, j + 1) * 2]);
    }
    const std::vector<float> demand = read_numbers(*f[2], n, where + ", demand");
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t k = set.node_index(i, static_cast<int64_t>(j) + 1);
      (demand[j] < 0 ? set.backhaul[k] : set.linehaul[k]) = demand[j] < 0 ? -demand[j] : demand[j];
    }
    set.capacity[r] = static_cast<float>(pk::number(*f[3], where + ", capacity"));
    std::size_t next = 4;
    if (variant.limit) set.route_limit[r] = static_cast<float>(pk::number(*f[next++], where + ", route_limit"));
    if (variant.tw) {
      const auto service = read_numbers(*f[next++], n, where + ", service_time");
      const auto start = read_numbers(*f[next++], n, where + ", tw_start");
      const auto end = read_numbers(*f[next++], n, where + ", tw_end");
      set.tw_end[set.node_index(i, 0)] = mvmoe::kDepotEnd;
      for (std::size_t j = 0; j < n; ++j) {
        const std::size_t k = set.node_index(i, static_cast<int64_t>(j) + 1);
        set.service[k] = service[j];
        set.tw_start[k] = start[j];
        set.tw_end[k] = end[j];
      }
    }
  }
  set.validate();
  return set;
}

std::string write_mvmoe_instances(const InstanceSet& set) {
  if (set.protocol != Protocol::Mvmoe) throw Error("the .pkl layout is MVMoE's; write routefinder-protocol data as .npz");
  if (set.num == 0) throw Error("no instances to write");
  const Variant variant = set.variants.front();
  for (const auto& v : set.variants) {
    if (v != variant) throw Error("a .pkl file holds one variant; this set mixes " + variant.name() + " and " + v.name());
  }
  pk::Writer w;
  std::vector<double> buf;
  auto column = [&](int64_t i, const std::vector<float>& src) {
    buf.clear();
    for (int64_t j = 1; j <= set.size; ++j) buf.push_back(src[set.node_index(i, j)]);
    w.float_list(buf.data(), buf.size());
  };
  auto point = [&](int64_t i, int64_t node) {
    const std::size_t k = set.node_index(i, node) * 2;
    const double xy[2] = {set.locs[k], set.locs[k + 1]};
    w.float_list(xy, 2);
  };
  auto record = [&](int64_t i) {
    w.mark();
    w.empty_list().mark();
    point(i, 0);
    w.appends();
    w.empty_list();
    for (int64_t start = 1; start <= set.size; start += 1000) {
      w.mark();
      for (int64_t j = start; j <= set.size && j < start + 1000; ++j) point(i, j);
      w.appends();
    }
    buf.clear();
    for (int64_t j = 1; j <= set.size; ++j) {
      const std::size_t k = set.node_index(i, j);
      buf.push_back(set.backhaul[k] > 0 ? -static_cast<double>(set.backhaul[k]) : set.linehaul[k]);
    }
    w.float_list(buf.data(), buf.size());
    w.number(set.capacity[static_cast<std::size_t>(i)]);
    if (variant.limit) w.number(set.route_limit[static_cast<std::size_t>(i)]);
    if (variant.tw) {
      column(i, set.service);
      column(i, set.tw_start);
      column(i, set.tw_end);
    }
    w.tuple();
  };
  // Records are appended to the top-level list in batches of 1000, as CPython does.
  w.empty_list();
  for (int64_t start = 0; start < set.num; start += 1000) {
    w.mark();
    for (int64_t i = start; i < set.num && i < start + 1000; ++i) record(i);
    w.appends();
  }
  return w.finish();
}

SolutionSet read_mvmoe_solutions(std::string_view bytes, const std::string& source) {
  const pk::Document doc = pk::Document::parse(bytes, source);
  const auto& records = pk::sequence(doc.root(), source + ": top level");
  SolutionSet out;
  out.source = source;
  for (std::size_t r = 0; r < records.size(); ++r) {
    const std::string where = source + ": solution " + std::to_string(r);
    const auto& f = pk::sequence(*records[r], 2, where);
    out.costs.push_back(pk::number(*f[0], where + ", cost"));
    const auto& nodes = pk::sequence(*f[1], where + ", tour");
    std::vector<int64_t> tour;
    tour.reserve(nodes.size());
    for (std::size_t k = 0; k < nodes.size(); ++k) tour.push_back(pk::integer(*nodes[k], where + ", tour[" + std::to_string(k) + "]"));
    out.tours.push_back(canonical_tour(tour));
  }
  return out;
}

std::string write_mvmoe_solutions(const SolutionSet& set) {
  pk::Writer w;
  w.empty_list().mark();
  for (int64_t r = 0; r < set.num(); ++r) {
    const auto ru = static_cast<std::size_t>(r);
    w.mark().number(set.costs[ru]);
    w.empty_list().mark();
    for (const int64_t node : set.tours[ru]) w.integer(node);
    w.appends();
    w.tuple();
  }
  w.appends();
  return w.finish();
}

}  // namespace nco
