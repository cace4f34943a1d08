#include "bench/kernel_bench.h"

#include <algorithm>
#include <chrono>
#include <functional>
#include <random>
#include <string>

#include "models/kernels/fast_attention.h"

namespace nco::train {

namespace {

constexpr int64_t kHead = 16;  // the kernels' head width

using Clock = std::chrono::steady_clock;

// The fastest of `repeats` rounds, in seconds per call; each round runs about 0.2 s (its call
// count taken from one timed call first), so that the clock's resolution does not matter.
double seconds_per_call(const std::function<void()>& call, int repeats) {
  const auto once = Clock::now();
  call();
  const double first = std::chrono::duration<double>(Clock::now() - once).count();
  const int64_t calls = first > 0 ? std::max<int64_t>(1, static_cast<int64_t>(0.2 / first)) : 1000;
  double best = first;
  for (int r = 0; r < repeats; ++r) {
    const auto start = Clock::now();
    for (int64_t i = 0; i < calls; ++i) call();
    best = std::min(best, std::chrono::duration<double>(Clock::now() - start).count() / static_cast<double>(calls));
  }
  return best;
}

// Uniform floats in [lo, hi) from one engine, filled in order (the same operands at every
// instruction set).
std::vector<float> uniform(std::mt19937& gen, std::size_t n, float lo, float hi) {
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v(n);
  for (auto& x : v) x = u(gen);
  return v;
}

}  // namespace

std::vector<KernelTiming> time_kernels(const KernelBenchShape& shape, int repeats, uint64_t seed) {
  const int64_t p = shape.rows, m = shape.width, h = shape.heads;
  std::mt19937 gen(static_cast<std::mt19937::result_type>(seed));
  // One instance's operands in the layouts the kernels take (fast_attention.h): q (H, P, 16),
  // keys_t (H, 16, M) with keys node by node (H, M, 16), values (H, M, 16) with values_t
  // (H, 16, M), an all-zero additive mask (P, M), the output's gradient (P, H * 16).
  const auto q = uniform(gen, static_cast<std::size_t>(h * p * kHead), -1, 1);
  const auto keys_t = uniform(gen, static_cast<std::size_t>(h * kHead * m), -1, 1);
  const auto values = uniform(gen, static_cast<std::size_t>(h * m * kHead), -1, 1);
  const auto grad_out = uniform(gen, static_cast<std::size_t>(p * h * kHead), -1, 1);
  std::vector<float> keys(keys_t.size()), values_t(values.size());
  for (int64_t head = 0; head < h; ++head) {
    for (int64_t j = 0; j < m; ++j) {
      for (int64_t k = 0; k < kHead; ++k) {
        keys[(head * m + j) * kHead + k] = keys_t[(head * kHead + k) * m + j];
        values_t[(head * kHead + k) * m + j] = values[(head * m + j) * kHead + k];
      }
    }
  }
  const std::vector<float> mask(static_cast<std::size_t>(p * m), 0.0f);
  // Every product of the glimpse has q k^T's multiply-adds: two forward, four backward.
  const double product_flops = 2.0 * static_cast<double>(h * p * m * kHead);
  std::vector<KernelTiming> timings;
  for (const auto isa : {model::kernels::Isa::Avx512, model::kernels::Isa::Avx2}) {
    const model::kernels::FastAttentionKernels* k = model::kernels::fast_attention_kernels(isa);
    if (k == nullptr) continue;
    std::vector<float> workspace(static_cast<std::size_t>(k->glimpse_workspace(m)));
    // Kept weights in the backward's padded rows, as training keeps them.
    const int64_t weights_stride = k->glimpse_weights_stride(m);
    std::vector<float> out(static_cast<std::size_t>(p * h * kHead)), weights(static_cast<std::size_t>(h * p * weights_stride));
    const auto forward = [&](float* kept, float* output) {
      k->glimpse(q.data(), p * kHead, kHead, keys_t.data(), values.data(), mask.data(), h, p, m, workspace.data(), output,
                 kept, weights_stride);
    };
    const auto report = [&](const std::string& kernel, double seconds, double flops) {
      timings.push_back({kernel, model::kernels::isa_name(isa), seconds, flops});
    };
    report("glimpse", seconds_per_call([&] { forward(nullptr, out.data()); }, repeats), 2 * product_flops);
    report("glimpse_keeping_weights", seconds_per_call([&] { forward(weights.data(), out.data()); }, repeats),
           2 * product_flops);
    // What a backward recomputing the weights runs: the scores and softmax, no values product.
    report("glimpse_weights_only", seconds_per_call([&] { forward(weights.data(), nullptr); }, repeats), product_flops);
    if (k->glimpse_backward == nullptr) continue;
    forward(weights.data(), out.data());  // the backward starts from the forward's own weights, as in training
    std::vector<float> backward_workspace(static_cast<std::size_t>(k->glimpse_backward_workspace(p, m)));
    std::vector<float> grad_q(q.size()), grad_keys_t(keys_t.size()), grad_values_t(values.size());
    const double backward = seconds_per_call(
        [&] {
          k->glimpse_backward(q.data(), p * kHead, kHead, keys.data(), values_t.data(), weights.data(), weights_stride,
                              grad_out.data(), h, p, m, backward_workspace.data(), grad_q.data(), grad_keys_t.data(),
                              grad_values_t.data());
        },
        repeats);
    report("glimpse_backward", backward, 4 * product_flops);
  }
  return timings;
}

JsonLine kernel_line(const KernelBenchShape& shape, const KernelTiming& t, double mm_gflops) {
  const std::string shape_key =
      "P=" + std::to_string(shape.rows) + " M=" + std::to_string(shape.width) + " H=" + std::to_string(shape.heads);
  const double gflops = t.flops_per_call / t.seconds_per_call / 1e9;
  JsonLine line;
  line.add("workload", "kernel " + t.kernel + " " + t.isa + " " + shape_key).add("mode", "kernel");
  line.add("kernel", t.kernel).add("isa", t.isa).add("rows", shape.rows).add("width", shape.width).add("heads", shape.heads);
  line.add("us_per_call", 1e6 * t.seconds_per_call).add("gflop_per_call", t.flops_per_call / 1e9).add("gflop_per_s", gflops);
  line.add("mm_gflop_per_s", mm_gflops).add("fraction_of_mm", gflops / mm_gflops);
  return line;
}

}  // namespace nco::train
