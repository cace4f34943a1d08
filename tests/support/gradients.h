// Gradient checks shared by the tests of hand-written backward passes.
#pragma once

#include <catch2/catch.hpp>

#include <torch/torch.h>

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

/// The largest elementwise difference relative to the largest magnitude of `b`.
inline double max_relative(const at::Tensor& a, const at::Tensor& b) {
  return ((a - b).abs().max() / b.abs().max().clamp_min(1e-30)).item<double>();
}

}  // namespace nco::test
