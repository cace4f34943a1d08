#include "problem/instance_set.h"

#include <cmath>

#include "core/error.h"
#include "core/strings.h"

namespace nco {

InstanceSet InstanceSet::neutral(Protocol protocol, int64_t num, int64_t size) {
  InstanceSet s;
  s.protocol = protocol;
  s.num = num;
  s.size = size;
  const auto n = static_cast<std::size_t>(num);
  const auto nodes = static_cast<std::size_t>(num * (size + 1));
  s.variants.assign(n, Variant{});
  s.locs.assign(nodes * 2, 0.0f);
  s.linehaul.assign(nodes, 0.0f);
  s.backhaul.assign(nodes, 0.0f);
  s.capacity.assign(n, 1.0f);
  s.tw_start.assign(nodes, 0.0f);
  s.tw_end.assign(nodes, kInf);
  s.service.assign(nodes, 0.0f);
  s.route_limit.assign(n, kInf);
  return s;
}

InstanceSet InstanceSet::slice(int64_t offset, int64_t count) const {
  if (offset < 0 || offset > num) {
    throw DataError(source + ": offset " + std::to_string(offset) + " is outside the " + std::to_string(num) +
                    " instances of the file");
  }
  if (count < 0) count = num - offset;
  if (offset + count > num) {
    throw DataError(source + ": instances " + std::to_string(offset) + ".." + std::to_string(offset + count - 1) +
                    " requested, the file has " + std::to_string(num));
  }
  InstanceSet out = *this;
  out.num = count;
  const auto take = [](const auto& v, int64_t per, int64_t from, int64_t n) {
    using V = std::decay_t<decltype(v)>;
    return V(v.begin() + from * per, v.begin() + (from + n) * per);
  };
  const int64_t nodes = size + 1;
  out.variants = take(variants, 1, offset, count);
  out.locs = take(locs, nodes * 2, offset, count);
  out.linehaul = take(linehaul, nodes, offset, count);
  out.backhaul = take(backhaul, nodes, offset, count);
  out.capacity = take(capacity, 1, offset, count);
  out.tw_start = take(tw_start, nodes, offset, count);
  out.tw_end = take(tw_end, nodes, offset, count);
  out.service = take(service, nodes, offset, count);
  out.route_limit = take(route_limit, 1, offset, count);
  return out;
}

void InstanceSet::validate() const {
  const auto n = static_cast<std::size_t>(num);
  const auto nodes = static_cast<std::size_t>(num * (size + 1));
  if (size < 1) throw DataError(source + ": instances need at least one customer");
  if (variants.size() != n || locs.size() != 2 * nodes || linehaul.size() != nodes || backhaul.size() != nodes ||
      capacity.size() != n || tw_start.size() != nodes || tw_end.size() != nodes || service.size() != nodes ||
      route_limit.size() != n) {
    throw DataError(source + ": inconsistent instance arrays (internal reader error)");
  }
  for (int64_t i = 0; i < num; ++i) {
    const std::string record = source + ": record " + std::to_string(i);
    const Variant& v = variants[static_cast<std::size_t>(i)];
    const float cap = capacity[static_cast<std::size_t>(i)];
    if (!std::isfinite(cap) || cap <= 0) throw DataError(record + ": capacity " + format_double(cap) + " is not positive");
    const float limit = route_limit[static_cast<std::size_t>(i)];
    if (std::isnan(limit) || limit <= 0) throw DataError(record + ": route limit " + format_double(limit) + " is not positive");
    if (v.limit != std::isfinite(limit)) {
      throw DataError(record + ": variant " + v.name() + (v.limit ? " needs a finite route limit" : " has no route limit, but one is set"));
    }
    for (int64_t j = 0; j <= size; ++j) {
      const std::size_t k = node_index(i, j);
      const std::string node = record + ": node " + std::to_string(j);
      if (!std::isfinite(locs[2 * k]) || !std::isfinite(locs[2 * k + 1])) {
        throw DataError(node + ": coordinate (" + format_double(locs[2 * k]) + ", " + format_double(locs[2 * k + 1]) +
                        ") is not finite");
      }
      const float q = linehaul[k], p = backhaul[k];
      if (!std::isfinite(q) || !std::isfinite(p) || q < 0 || p < 0) {
        throw DataError(node + ": demand (delivery " + format_double(q) + ", pickup " + format_double(p) + ") must be finite and >= 0");
      }
      if (j == 0 && (q != 0 || p != 0)) throw DataError(node + ": the depot has a demand");
      if (q > cap || p > cap) {
        throw DataError(node + ": demand " + format_double(std::max(q, p)) + " exceeds the capacity " + format_double(cap) +
                        " (the instance is infeasible)");
      }
      if (p > 0 && !v.backhaul) throw DataError(node + ": a pickup demand in variant " + v.name() + ", which has no backhauls");
      if (q > 0 && p > 0) throw DataError(node + ": both a delivery and a pickup (a customer is one or the other)");
      if (j > 0 && protocol == Protocol::RouteFinder && q == 0 && p == 0) {
        throw DataError(node + ": zero demand; the routefinder rules only serve customers with a delivery or a pickup");
      }
      const float a = tw_start[k], b = tw_end[k], s = service[k];
      if (!std::isfinite(a) || std::isnan(b) || !std::isfinite(s) || s < 0 || a > b) {
        throw DataError(node + ": time window [" + format_double(a) + ", " + format_double(b) + "] with service " +
                        format_double(s) + " is not a valid window");
      }
      if (!v.tw && (a != 0 || std::isfinite(b) || s != 0)) {
        throw DataError(node + ": variant " + v.name() + " has no time windows, but node data has them");
      }
    }
    if (v.tw && !std::isfinite(tw_end[node_index(i, 0)])) {
      throw DataError(record + ": variant " + v.name() + " needs a finite depot time window");
    }
  }
}

}  // namespace nco
