#include "bench/op_categories.h"

#include <algorithm>

#include "bench/flop_counter.h"

namespace nco::train {

namespace {

bool named_in(const std::string& name, std::initializer_list<const char*> names) {
  return std::any_of(names.begin(), names.end(), [&](const char* n) { return name == n; });
}

bool contains(const std::string& name, const char* part) { return name.find(part) != std::string::npos; }

}  // namespace

std::string op_category(const std::string& name) {
  if (counted_as_product(name)) return "products";
  if (name.rfind("autograd::", 0) == 0) return "autograd";
  if (contains(name, "softmax") || contains(name, "_norm")) return "softmax_norm";
  if (named_in(name, {"aten::exponential_", "aten::multinomial", "aten::argmax", "aten::max", "aten::topk", "aten::sort",
                      "aten::uniform_", "aten::random_", "nco::sample_rows"})) {
    return "sampling";
  }
  if (named_in(name, {"aten::copy_", "aten::clone", "aten::contiguous", "aten::cat", "aten::stack", "aten::index",
                      "aten::index_select", "aten::index_put_", "aten::gather", "aten::scatter", "aten::scatter_",
                      "aten::scatter_add_", "aten::masked_fill_", "aten::masked_fill", "aten::masked_scatter_", "aten::fill_",
                      "aten::zero_", "aten::zeros", "aten::zeros_like", "aten::ones", "aten::full", "aten::empty",
                      "aten::empty_like", "aten::empty_strided", "aten::new_zeros", "aten::new_empty", "aten::resize_",
                      "aten::repeat", "aten::to", "aten::_to_copy"})) {
    return "memory";
  }
  if (named_in(name, {"aten::select", "aten::slice", "aten::as_strided", "aten::view", "aten::reshape", "aten::_reshape_alias",
                      "aten::unsqueeze", "aten::squeeze", "aten::expand", "aten::expand_as", "aten::permute",
                      "aten::transpose", "aten::t", "aten::narrow", "aten::alias", "aten::detach", "aten::unbind",
                      "aten::split", "aten::chunk", "aten::flatten", "aten::unflatten", "aten::squeeze_", "aten::unsqueeze_",
                      "aten::lift_fresh", "aten::result_type"})) {
    return "views";
  }
  return "elementwise";
}

std::vector<CategoryTime> by_category(const std::vector<OpTime>& ops) {
  std::vector<CategoryTime> out;
  for (const char* c : kOpCategories) out.push_back({c, 0.0, 0});
  for (const auto& op : ops) {
    const std::string c = op_category(op.name);
    auto it = std::find_if(out.begin(), out.end(), [&](const CategoryTime& t) { return t.category == c; });
    it->self_seconds += op.self_seconds;
    it->calls += op.calls;
  }
  return out;
}

}  // namespace nco::train
