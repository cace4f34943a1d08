#include "search/row_draws.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/types.h>

#include "core/error.h"
#include "models/row_argmax.h"

namespace nco::search {

namespace {

uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace

uint64_t row_seed(uint64_t seed, int64_t instance, int64_t augmentation) {
  return splitmix64(splitmix64(splitmix64(seed) ^ static_cast<uint64_t>(instance)) ^ static_cast<uint64_t>(augmentation));
}

RowDraws::RowDraws(const std::vector<uint64_t>& seeds) {
  streams_.reserve(seeds.size());
  for (const uint64_t s : seeds) streams_.push_back(at::detail::createCPUGenerator(s));
}

at::Tensor RowDraws::uniforms(at::IntArrayRef shape) {
  std::vector<at::Tensor> rows;
  rows.reserve(streams_.size());
  for (auto& g : streams_) rows.push_back(torch::rand(shape, g, torch::kFloat32));
  return torch::stack(rows);
}

at::Tensor draw_by_inversion(const at::Tensor& probs, const at::Tensor& u) {
  if (probs.dim() != 3 || u.sizes() != probs.sizes().slice(0, 2)) {
    throw Error("draw_by_inversion: probabilities " + c10::str(probs.sizes()) + " and draws " + c10::str(u.sizes()));
  }
  const int64_t m = probs.size(2);
  const auto cumulative = probs.cumsum(2);
  const auto target = (u * cumulative.select(2, m - 1)).unsqueeze(2);
  auto node = (cumulative <= target).sum(2).clamp_max(m - 1);
  const auto zero = probs.gather(2, node.unsqueeze(2)).squeeze(2) == 0;
  if (zero.any().item<bool>()) node = torch::where(zero, model::row_argmax(probs), node);
  return node;
}

}  // namespace nco::search
