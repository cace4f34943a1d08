// The encoders' self-attention in nco's fused kernel (models/fast_encoder.h) against the official
// multi_head_attention: the same function to float round-off at node counts around the kernel's
// register and row blocks, on every instruction set this CPU runs; the official bits wherever
// Fast was not asked for, a gradient is recorded or the head width is not 16; and the switch
// reaching every encoder layer of a model.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>

#include "models/blocks.h"
#include "models/fast_decoder.h"
#include "models/fast_encoder.h"
#include "models/model.h"
#include "support/models.h"
#include "support/skip.h"

using namespace nco;
using namespace nco::model;

namespace {

double largest_abs(const at::Tensor& t) { return t.abs().max().item<double>(); }

// (B, H, N, 16) as reshape_by_heads leaves a (B, N, H*16) projection.
at::Tensor heads_of(int64_t b, int64_t n, int64_t h, double scale) {
  return (torch::randn({b, n, h, 16}) * scale).transpose(1, 2);
}

}  // namespace

TEST_CASE("the fast self-attention is the official attention to float round-off at every node count", "[models][fast]") {
  if (!fast_attention_available()) NCO_SKIP(Missing::Tool, "no fast kernels at this instruction set (AVX2 or AVX-512 needed)");
  torch::NoGradGuard no_grad;
  torch::manual_seed(5);
  for (const int64_t n : {1, 7, 16, 17, 51, 101, 201}) {
    DYNAMIC_SECTION("N = " << n) {
      const int64_t b = 3, h = 8;
      const auto q = heads_of(b, n, h, 2.0), k = heads_of(b, n, h, 2.0), v = heads_of(b, n, h, 1.0);
      const auto official = multi_head_attention(q, k, v);
      // The kernel is the glimpse's with every node visible, so the glimpse's bound holds: each
      // output is a convex combination of values whose weights carry a few float32 roundings
      // (the polynomial exp and the sums), 2e-6 of the largest value magnitude (test_fast_attention.cpp).
      for (const auto isa : {kernels::Isa::Avx2, kernels::Isa::Avx512}) {
        const auto* kernel = kernels::fast_attention_kernels(isa);
        if (kernel == nullptr) continue;
        const auto fast = fast_multi_head_attention(q, k, v, kernel);
        REQUIRE(fast.sizes() == official.sizes());
        INFO(kernels::isa_name(isa) << ": max |fast - official| = " << largest_abs(fast - official));
        CHECK(largest_abs(fast - official) <= 2e-6 * std::max(1.0, largest_abs(v)));
        // One node: its own values, exactly (a weight of exactly 1).
        if (n == 1) CHECK(torch::equal(fast, official));
      }
      // Through the arithmetic switch, the active kernels.
      CHECK(torch::equal(self_attention(q, k, v, DecoderArithmetic::Fast), fast_multi_head_attention(q, k, v)));
    }
  }
}

TEST_CASE("self-attention keeps the official bits unless Fast is asked for without a recorded gradient", "[models][fast]") {
  torch::manual_seed(6);
  const int64_t b = 2, n = 21, h = 4;
  auto q = heads_of(b, n, h, 2.0), k = heads_of(b, n, h, 2.0), v = heads_of(b, n, h, 1.0);
  {
    torch::NoGradGuard no_grad;
    const auto official = multi_head_attention(q, k, v);
    CHECK(torch::equal(self_attention(q, k, v, DecoderArithmetic::Official), official));
    CHECK(torch::equal(self_attention(q, k, v, DecoderArithmetic::Reference), official));
    // Heads of 8: not a shape the kernels cover, so the official path, whatever was asked.
    const auto q8 = q.reshape({b, h, n * 2, 8}), k8 = k.reshape({b, h, n * 2, 8}), v8 = v.reshape({b, h, n * 2, 8});
    CHECK_FALSE(fast_multi_head_attention(q8, k8, v8).defined());
    CHECK(torch::equal(self_attention(q8, k8, v8, DecoderArithmetic::Fast), multi_head_attention(q8, k8, v8)));
    if (fast_attention_available()) CHECK_FALSE(torch::equal(self_attention(q, k, v, DecoderArithmetic::Fast), official));
  }
  // Under autograd the kernel (forward only) is not used: the official bits, and a gradient.
  q = q.detach().requires_grad_(true);
  const auto tracked = self_attention(q, k, v, DecoderArithmetic::Fast);
  CHECK(torch::equal(tracked, multi_head_attention(q, k, v)));
  tracked.sum().backward();
  CHECK(q.grad().defined());
}

TEST_CASE("a model's arithmetic reaches every encoder layer's self-attention", "[models][fast]") {
  for (const char* backbone : {"mtpomo", "routefinder", "cada"}) {
    DYNAMIC_SECTION(backbone) {
      auto config = test::small(backbone, "pre");
      if (std::string(backbone) != "mtpomo") {
        config.protocol = Protocol::RouteFinder;
        config.task.reset();
      }
      auto m = build_model(config);
      auto count = [&](DecoderArithmetic wanted) {
        int64_t layers = 0, set = 0;
        for (const auto& module : m->modules()) {
          if (const auto* a = dynamic_cast<const AttentionArithmetic*>(module.get())) {
            ++layers;
            set += a->attention_arithmetic() == wanted;
          }
        }
        return std::pair<int64_t, int64_t>{layers, set};
      };
      CHECK(count(DecoderArithmetic::Official).second == count(DecoderArithmetic::Official).first);
      m->set_arithmetic(DecoderArithmetic::Fast);
      const auto [layers, fast] = count(DecoderArithmetic::Fast);
      CHECK(layers >= config.encoder_layers);
      CHECK(fast == layers);
      CHECK(m->light_decoder().arithmetic() == DecoderArithmetic::Fast);
      auto fused_under_autograd = [&] {
        int64_t fused = 0;
        for (const auto& module : m->modules()) {
          if (const auto* a = dynamic_cast<const AttentionArithmetic*>(module.get())) fused += a->attention_fused_under_autograd();
        }
        return fused;
      };
      CHECK(fused_under_autograd() == 0);
      m->set_arithmetic(DecoderArithmetic::Fast, /*fused_encoder_under_autograd=*/true);  // train.fast_encoder
      CHECK(fused_under_autograd() == layers);
      m->set_arithmetic(DecoderArithmetic::Official);
      CHECK(count(DecoderArithmetic::Official).second == layers);
      CHECK(fused_under_autograd() == 0);
    }
  }
}

TEST_CASE("an encoder trained in nco's arithmetic runs only where asked, and lays out its norms' outputs", "[models][fast]") {
  // The wiring only: that the path computes the official function is the attention's derived
  // bound (test_fast_training.cpp) and the golden training steps with train.fast_encoder
  // (tests/train/test_train_step_golden.cpp, whose tolerances are derived from the step's sums).
  if (!fast_attention_available()) NCO_SKIP(Missing::Tool, "no fast kernels at this instruction set (AVX2 or AVX-512 needed)");
  torch::manual_seed(8);
  auto config = test::small("mtpomo", "pre");  // instance norm: the layout the switch lays out
  config.embedding = 64;                       // heads 16 wide, as the kernels need
  config.ff_hidden = 128;
  auto m = build_model(config);
  m->train();
  const Instance batch = test::bundled("CVRP", 3);
  const auto encode = [&](DecoderArithmetic arithmetic, bool fused) {
    m->set_arithmetic(arithmetic, fused);
    m->zero_grad();
    m->begin(batch, c10::nullopt);
    const auto h = m->node_embeddings();
    h.pow(2).sum().backward();
    return std::make_pair(h.detach(), m->parameters().front().grad().clone());
  };
  const auto [official, official_grad] = encode(DecoderArithmetic::Official, false);
  const auto [fast_only, fast_only_grad] = encode(DecoderArithmetic::Fast, false);
  const auto [switch_only, switch_only_grad] = encode(DecoderArithmetic::Official, true);
  CHECK(torch::equal(fast_only, official));  // under autograd, Fast alone leaves the encoder official
  CHECK(torch::equal(switch_only, official));
  CHECK(torch::equal(fast_only_grad, official_grad));
  CHECK(torch::equal(switch_only_grad, official_grad));
  CHECK_FALSE(official.is_contiguous());  // instance norm's transposed output, as the official code has it
  const auto [fused, fused_grad] = encode(DecoderArithmetic::Fast, true);
  CHECK(fused.is_contiguous());
  CHECK_FALSE(torch::equal(fused, official));  // the fused path ran
  CHECK_FALSE(torch::equal(fused_grad, official_grad));
}
