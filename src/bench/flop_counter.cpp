#include "bench/flop_counter.h"

#include <ATen/record_function.h>
#include <torch/types.h>

#include <algorithm>
#include <atomic>
#include <iterator>
#include <string>
#include <cstring>

#include "core/error.h"

namespace nco::train {

namespace {

std::atomic<double> counted_flops{0.0};
std::atomic<int64_t> counted_calls{0};
std::atomic<bool> counter_live{false};

// The sizes of input `i` of the call, or empty if it is not a tensor.
c10::IntArrayRef sizes_of(const at::RecordFunction& fn, std::size_t i) {
  const auto inputs = fn.inputs();
  if (i >= inputs.size() || !inputs[i].isTensor()) return {};
  return inputs[i].toTensor().sizes();
}

// 2 m k n for A (.., m, k) @ B (.., k, n), times the batch of a batched product.
double product_flops(c10::IntArrayRef a, c10::IntArrayRef b) {
  if (a.size() < 2 || b.size() < 2) return 0.0;
  double batch = 1.0;
  for (std::size_t d = 0; d + 2 < a.size(); ++d) batch *= static_cast<double>(a[d]);
  return 2.0 * batch * static_cast<double>(a[a.size() - 2]) * static_cast<double>(a.back()) * static_cast<double>(b.back());
}

void add(double flops) {
  double seen = counted_flops.load();
  while (!counted_flops.compare_exchange_weak(seen, seen + flops)) {
  }
  ++counted_calls;
}

// mm(a, b), bmm(a, b): operands 0 and 1; addmm / baddbmm / addbmm(self, a, b) and their
// in-place forms (separate operators): 1 and 2. Out= overloads share their operator's name.
constexpr const char* two_operand[] = {"aten::mm", "aten::bmm", "nco::batched_matmul", "nco::fused_pointer", "nco::fast_pointer"};
constexpr const char* accumulating[] = {"aten::addmm", "aten::baddbmm", "aten::addbmm", "aten::addmm_", "aten::baddbmm_", "aten::addbmm_"};
// The blocked and the fast glimpse (q, keys_t, values): q k^T, then weights v.
constexpr const char* glimpses[] = {"nco::blocked_glimpse", "nco::fast_glimpse"};
// The fast glimpse's backward (q, keys_t, values): four products of q k^T's size (dW, dq, dkeys, dvalues).
constexpr const char* glimpse_backwards[] = {"nco::fast_glimpse_backward"};

std::unique_ptr<at::ObserverContext> on_call(const at::RecordFunction& fn) {
  const char* name = fn.name();
  for (const char* op : two_operand) {
    if (std::strcmp(name, op) == 0) return add(product_flops(sizes_of(fn, 0), sizes_of(fn, 1))), nullptr;
  }
  for (const char* op : glimpses) {  // the second product has as many FLOPs as the first
    if (std::strcmp(name, op) == 0) return add(2 * product_flops(sizes_of(fn, 0), sizes_of(fn, 1))), nullptr;
  }
  for (const char* op : glimpse_backwards) {
    if (std::strcmp(name, op) == 0) return add(4 * product_flops(sizes_of(fn, 0), sizes_of(fn, 1))), nullptr;
  }
  for (const char* op : accumulating) {
    if (std::strcmp(name, op) == 0) return add(product_flops(sizes_of(fn, 1), sizes_of(fn, 2))), nullptr;
  }
  return nullptr;
}

}  // namespace

bool counted_as_product(const std::string& name) {
  const auto in = [&](const auto& names) {
    return std::any_of(std::begin(names), std::end(names), [&](const char* op) { return name == op; });
  };
  return in(two_operand) || in(accumulating) || in(glimpses) || in(glimpse_backwards);
}

FlopCounter::FlopCounter() {
  if (counter_live.exchange(true)) throw Error("FlopCounter: another counter is already live");
  counted_flops = 0.0;
  counted_calls = 0;
  handle_ = at::addGlobalCallback(at::RecordFunctionCallback(on_call).needsInputs(true).scopes({at::RecordScope::FUNCTION}));
}

FlopCounter::~FlopCounter() {
  at::removeCallback(handle_);
  counter_live = false;
}

double FlopCounter::flops() const { return counted_flops.load(); }
int64_t FlopCounter::calls() const { return counted_calls.load(); }

}  // namespace nco::train
