// Hand-made instances for the rule tests: a few customers whose every mask entry can be worked
// out by hand.
#pragma once

#include <torch/types.h>

#include <array>
#include <vector>

#include "envs/env.h"
#include "envs/instance.h"

namespace nco::test {

struct ToyNode {
  float x = 0, y = 0;
  float delivery = 0;   ///< in capacity units of `Toy::capacity`
  float pickup = 0;
  float tw_start = 0, tw_end = kInf, service = 0;
};

struct Toy {
  Protocol protocol = Protocol::Mvmoe;
  Variant variant;
  float capacity = 10;
  float route_limit = kInf;
  std::vector<ToyNode> nodes;  ///< nodes[0] is the depot
};

inline Instance make_instance(const Toy& toy, int64_t copies = 1) {
  const auto n = static_cast<int64_t>(toy.nodes.size()) - 1;
  InstanceSet set = InstanceSet::neutral(toy.protocol, copies, n);
  set.source = "toy";
  for (int64_t i = 0; i < copies; ++i) {
    set.variants[static_cast<std::size_t>(i)] = toy.variant;
    set.capacity[static_cast<std::size_t>(i)] = toy.capacity;
    set.route_limit[static_cast<std::size_t>(i)] = toy.route_limit;
    for (int64_t j = 0; j <= n; ++j) {
      const ToyNode& node = toy.nodes[static_cast<std::size_t>(j)];
      const auto k = set.node_index(i, j);
      set.locs[2 * k] = node.x;
      set.locs[2 * k + 1] = node.y;
      set.linehaul[k] = node.delivery;
      set.backhaul[k] = node.pickup;
      set.tw_start[k] = node.tw_start;
      set.tw_end[k] = node.tw_end;
      set.service[k] = node.service;
    }
  }
  set.validate();
  return Instance::from_set(set);
}

/// CVRP on the x axis: 1 at 0.1 (delivers 4), 2 at 0.2 (5), 3 at 0.3 (2); capacity 10.
inline Toy line_cvrp_toy() {
  Toy t;
  t.variant = Variant::parse("CVRP");
  t.nodes = {{0, 0}, {0.1f, 0, 4}, {0.2f, 0, 5}, {0.3f, 0, 2}};
  return t;
}

/// Options for replaying one hand-chosen trajectory per instance.
inline EnvOptions single_trajectory() {
  EnvOptions o;
  o.multi_start = false;
  o.pomo_size = 1;
  return o;
}

}  // namespace nco::test
