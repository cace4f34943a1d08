#include "envs/instance.h"

#include <torch/types.h>

#include <cmath>

#include "core/error.h"
#include "core/strings.h"

namespace nco {

int64_t Instance::batch() const { return locs.size(0); }
int64_t Instance::size() const { return locs.size(1) - 1; }

std::vector<Variant> Instance::variants() const {
  const int64_t b = batch();
  const auto o = open.to(torch::kBool).contiguous(), bh = has_backhaul.contiguous(), mb = mixed.contiguous(),
             l = has_limit.contiguous(), tw = has_tw.contiguous();
  std::vector<Variant> out(static_cast<std::size_t>(b));
  for (int64_t i = 0; i < b; ++i) {
    auto& v = out[static_cast<std::size_t>(i)];
    v.open = o[i].item<bool>();
    v.backhaul = bh[i].item<bool>();
    v.mixed = mb[i].item<bool>();
    v.limit = l[i].item<bool>();
    v.tw = tw[i].item<bool>();
  }
  return out;
}

namespace {

torch::Tensor floats(const std::vector<float>& v, std::vector<int64_t> shape) {
  return torch::from_blob(const_cast<float*>(v.data()), shape, torch::kFloat32).clone();
}

torch::Tensor flags(const std::vector<Variant>& variants, bool Variant::*flag) {
  std::vector<uint8_t> bits;
  for (const auto& v : variants) bits.push_back(v.*flag ? 1 : 0);
  return torch::from_blob(bits.data(), {static_cast<int64_t>(bits.size())}, torch::kUInt8).clone().to(torch::kBool);
}

std::vector<float> host(const torch::Tensor& t) {
  const auto c = t.to(torch::kFloat32).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

}  // namespace

Instance Instance::from_set(const InstanceSet& set) {
  const int64_t b = set.num, n1 = set.nodes();
  Instance inst;
  inst.protocol = set.protocol;
  inst.source = set.source;
  inst.locs = floats(set.locs, {b, n1, 2});
  inst.capacity = floats(set.capacity, {b});
  const auto per_node_capacity = inst.capacity.unsqueeze(1);
  inst.linehaul = floats(set.linehaul, {b, n1}) / per_node_capacity;
  inst.backhaul = floats(set.backhaul, {b, n1}) / per_node_capacity;
  inst.tw_start = floats(set.tw_start, {b, n1});
  inst.tw_end = floats(set.tw_end, {b, n1});
  inst.service = floats(set.service, {b, n1});
  inst.route_limit = floats(set.route_limit, {b});
  inst.open = flags(set.variants, &Variant::open);
  inst.has_backhaul = flags(set.variants, &Variant::backhaul);
  inst.mixed = flags(set.variants, &Variant::mixed);
  inst.has_limit = flags(set.variants, &Variant::limit);
  inst.has_tw = flags(set.variants, &Variant::tw);
  return inst;
}

InstanceSet Instance::to_set(DemandUnits units) const {
  InstanceSet set = InstanceSet::neutral(protocol, batch(), size());
  set.source = source;
  set.variants = variants();
  set.locs = host(locs);
  set.tw_start = host(tw_start);
  set.tw_end = host(tw_end);
  set.service = host(service);
  set.route_limit = host(route_limit);
  if (units == DemandUnits::Normalised) {
    set.linehaul = host(linehaul);
    set.backhaul = host(backhaul);
    set.capacity.assign(static_cast<std::size_t>(batch()), 1.0f);
    return set;
  }
  // In capacity units the demands are integers (the MVMoE layout stores them so); fl(k/c)*c is
  // within a few ulps of k, so rounding recovers k exactly.
  set.capacity = host(capacity);
  const auto scale = capacity.unsqueeze(1);
  const auto lh = linehaul * scale, bh = backhaul * scale;
  const auto lh_int = lh.round(), bh_int = bh.round();
  const double off = std::max((lh - lh_int).abs().max().item<double>(), (bh - bh_int).abs().max().item<double>());
  if (off > 1e-3) {
    throw Error("demands are not integers in units of the capacity (off by " + format_double(off) +
                "); the .pkl layout stores integer demands, write .npz instead");
  }
  set.linehaul = host(lh_int);
  set.backhaul = host(bh_int);
  return set;
}

Instance Instance::slice(int64_t begin, int64_t end) const {
  Instance out = *this;
  for (at::Tensor* t : {&out.locs, &out.linehaul, &out.backhaul, &out.tw_start, &out.tw_end, &out.service,
                        &out.route_limit, &out.capacity, &out.open, &out.has_backhaul, &out.mixed, &out.has_limit,
                        &out.has_tw}) {
    *t = t->slice(0, begin, end);
  }
  return out;
}

Instance Instance::repeat_blocks(int64_t times) const {
  Instance out = *this;
  for (at::Tensor* t : {&out.locs, &out.linehaul, &out.backhaul, &out.tw_start, &out.tw_end, &out.service,
                        &out.route_limit, &out.capacity, &out.open, &out.has_backhaul, &out.mixed, &out.has_limit,
                        &out.has_tw}) {
    std::vector<int64_t> reps(static_cast<std::size_t>(t->dim()), 1);
    reps[0] = times;
    *t = t->repeat(reps);
  }
  return out;
}

}  // namespace nco
