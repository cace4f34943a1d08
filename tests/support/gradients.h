// Inputs and gradient checks shared by the tests of hand-written backward passes.
#pragma once

#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

namespace nco::test {

// Every element of every input, nudged by +-1e-6 in place: the central difference of the scalar
// `loss()` must equal the analytic gradient (float64 inputs).
inline void check_finite_differences(const std::function<at::Tensor()>& loss, const std::vector<at::Tensor>& inputs,
                                     const std::vector<at::Tensor>& analytic) {
  const double eps = 1e-6;
  torch::NoGradGuard no_grad;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    auto flat = inputs[i].view(-1);
    for (int64_t j = 0; j < flat.numel(); ++j) {
      const double x = flat[j].item<double>();
      flat[j] = x + eps;
      const double up = loss().item<double>();
      flat[j] = x - eps;
      const double down = loss().item<double>();
      flat[j] = x;
      INFO("input " << i << " element " << j);
      CHECK(analytic[i].reshape(-1)[j].item<double>() == Approx((up - down) / (2 * eps)).margin(1e-7).epsilon(1e-6));
    }
  }
}

/// Random pointer inputs: state (B, P, d) and keys (B, d, M) that require gradients, about 30 %
/// of the nodes hidden per row at random (never node 0, so no row is all hidden), as the boolean
/// `allowed` and its 0 / -inf `mask`.
struct PointerInputs {
  at::Tensor state, keys, allowed, mask;
};
inline PointerInputs pointer_inputs(uint64_t seed, torch::Dtype dtype, int64_t b, int64_t p, int64_t m, int64_t d) {
  torch::manual_seed(seed);
  const auto opts = torch::TensorOptions().dtype(dtype);
  PointerInputs in;
  in.state = torch::randn({b, p, d}, opts).requires_grad_(true);
  in.keys = torch::randn({b, d, m}, opts).requires_grad_(true);
  in.allowed = torch::rand({b, p, m}) > 0.3;
  in.allowed.select(2, 0).fill_(true);
  in.mask = torch::zeros({b, p, m}, opts).masked_fill_(~in.allowed, -INFINITY);
  return in;
}

/// The largest elementwise difference relative to the largest magnitude of `b`.
inline double max_relative(const at::Tensor& a, const at::Tensor& b) {
  return ((a - b).abs().max() / b.abs().max().clamp_min(1e-30)).item<double>();
}

}  // namespace nco::test
