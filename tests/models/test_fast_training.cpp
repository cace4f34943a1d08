// The glimpse's fused backward (train.fast_attention, fast_decoder.h: fast_glimpse_backward)
// against the official backward (four batched products and torch's softmax backward): the same
// gradients to float round-off, by a bound derived from the arithmetic, at every width and row
// count the vector loops split differently, for every instruction set that has it (AVX-512); and the
// decoder's wiring under autograd (only where asked, forward and backward). The training step's
// update with it against the official Trainer: tests/train/test_train_step_golden.cpp.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/autograd.h>

#include <cmath>

#include "models/blocks.h"
#include "models/fast_decoder.h"
#include "models/fast_encoder.h"
#include "models/glimpse.h"
#include "models/saved_activations.h"
#include "support/skip.h"

using namespace nco;
using namespace nco::model;

namespace {

constexpr double kU = 1.0 / (1 << 24);  // float32's unit round-off

at::Tensor allowed_for_backward(int64_t b, int64_t p, int64_t m) {
  auto allowed = torch::rand({b, p, m}) > 0.4;
  allowed.select(2, 0).fill_(true);
  return allowed;
}

struct Gradients {
  at::Tensor q, keys_t, values;
};

// A bound on |fast - official| per element of each gradient. Each path computes, per head and
// query row, dW = g V^T (16 terms), c = sum_j w dW (M terms), dS = w (dW - c) / 4, then
// dq = dS K (M terms), dK^T = q^T dS (P terms), dV = w^T g (P terms), in its own order. A sum of
// n terms is off by at most n u times the sum of the terms' magnitudes (u = 2^-24); dS inherits
// dW's and c's errors plus three roundings; the weights w are the same tensor on both sides. The
// two paths' errors add: twice the bound of one. Computed in double from the magnitudes.
Gradients round_off_bound(const at::Tensor& q, const at::Tensor& keys_t, const at::Tensor& values, const at::Tensor& w,
                          const at::Tensor& g) {
  const int64_t b = q.size(0), h = q.size(1), p = q.size(2), m = keys_t.size(3), d = q.size(3);
  const auto Q = q.to(torch::kDouble).abs(), K = keys_t.to(torch::kDouble).abs().transpose(2, 3);  // (B,H,M,d)
  const auto V = values.to(torch::kDouble).abs(), W = w.to(torch::kDouble);
  const auto G = g.to(torch::kDouble).view({b, p, h, d}).transpose(1, 2);  // (B,H,P,d)
  const auto dw = torch::matmul(G, values.to(torch::kDouble).transpose(2, 3));  // (B,H,P,M), exact enough
  const auto c = (W * dw).sum(3, true);
  const auto ds = W * (dw - c) / 4;
  const auto dw_mag = torch::matmul(G.abs(), V.transpose(2, 3));
  const auto err_dw = static_cast<double>(d) * kU * dw_mag;
  const auto err_c = (W * err_dw).sum(3, true) + static_cast<double>(m) * kU * (W * dw.abs()).sum(3, true);
  const auto err_ds = W * (err_dw + err_c + 3 * kU * (dw.abs() + c.abs())) / 4;
  const auto dq = torch::matmul(err_ds, K) + static_cast<double>(m) * kU * torch::matmul(ds.abs(), K);
  const auto dk_t = torch::matmul(Q.transpose(2, 3), err_ds) + static_cast<double>(p) * kU * torch::matmul(Q.transpose(2, 3), ds.abs());
  const auto dv = static_cast<double>(p) * kU * torch::matmul(W.transpose(2, 3), G.abs());
  return {2 * dq, 2 * dk_t, 2 * dv};
}

// The official gradients of the glimpse at (q, keys, mask) for the output gradient g, and the
// weights its forward formed (the plain expression: softmax(q k^T / 4 + mask)).
Gradients official_gradients(const at::Tensor& q_leaf, const at::Tensor& keys_t_leaf, const at::Tensor& values_leaf,
                             const at::Tensor& allowed, const at::Tensor& g, DecoderArithmetic arithmetic = DecoderArithmetic::Official) {
  const auto q = q_leaf.transpose(1, 2);  // reshape_by_heads' layout
  const GlimpseKeys keys{keys_t_leaf, values_leaf};
  const auto out = glimpse(q, keys, NodeMask::of(allowed), arithmetic);
  const auto grads = torch::autograd::grad({out}, {q_leaf, keys_t_leaf, values_leaf}, {g});
  return {grads[0].transpose(1, 2), grads[1], grads[2]};
}

double max_abs_difference(const at::Tensor& a, const at::Tensor& b) { return (a - b).abs().max().item<double>(); }

void check_within(const char* what, const at::Tensor& fast, const at::Tensor& official, const at::Tensor& bound) {
  const auto excess = ((fast - official).abs().to(torch::kDouble) - bound).max().item<double>();
  INFO(what << ": max |fast - official| = " << (fast - official).abs().max().item<double>()
            << ", max bound = " << bound.max().item<double>());
  CHECK(excess <= 0);
}

std::vector<std::pair<const char*, const kernels::FastAttentionKernels*>> backward_kernel_sets() {
  std::vector<std::pair<const char*, const kernels::FastAttentionKernels*>> out;
  for (const auto isa : {kernels::Isa::Avx2, kernels::Isa::Avx512}) {
    const auto* k = kernels::fast_attention_kernels(isa);
    if (k != nullptr && k->glimpse_backward != nullptr) out.emplace_back(kernels::isa_name(isa), k);
  }
  return out;
}

}  // namespace

TEST_CASE("the fused glimpse backward gives the official gradients to float round-off at every width", "[models][fast]") {
  const auto isas = backward_kernel_sets();
  if (isas.empty()) NCO_SKIP(Missing::Tool, "this CPU runs no fused glimpse backward (it needs AVX2 + FMA or AVX-512)");
  torch::manual_seed(17);
  // Widths around the 16-float partial sums and rows around nothing in particular (the kernel
  // works row by row); heads of 16 as the kernels need.
  for (const int64_t m : {1, 5, 16, 17, 33, 51, 101}) {
    for (const int64_t p : {1, 3, 20, 50}) {
      DYNAMIC_SECTION("M = " << m << ", P = " << p) {
        const int64_t b = 2, h = 4, d = 16;
        const auto q_leaf = (torch::randn({b, p, h, d}) * 2).requires_grad_();
        const auto keys_t = (torch::randn({b, h, d, m}) * 2).requires_grad_();
        const auto values = torch::randn({b, h, m, d}).requires_grad_();
        const auto allowed = allowed_for_backward(b, p, m);
        const auto g = torch::randn({b, p, h * d});
        const Gradients official = official_gradients(q_leaf, keys_t, values, allowed, g);
        const torch::NoGradGuard no_grad;
        const auto q = q_leaf.detach().transpose(1, 2);
        const auto weights = torch::softmax(torch::matmul(q, keys_t.detach()) / 4 + additive_mask(allowed).unsqueeze(1), 3).contiguous();
        const Gradients bound = round_off_bound(q, keys_t.detach(), values.detach(), weights, g);
        for (const auto& [isa, kernels] : isas) {
          INFO("instruction set " << isa);
          const auto fast = fast_glimpse_backward(q, keys_t.detach(), values.detach(), weights, g, kernels);
          REQUIRE(fast.size() == 3);
          check_within("dq", fast[0], official.q, bound.q);
          check_within("dkeys_t", fast[1], official.keys_t, bound.keys_t);
          check_within("dvalues", fast[2], official.values, bound.values);
          // A masked node has exactly zero weight, so it gets exactly no gradient in its values.
          const auto hidden_everywhere = (~allowed).all(1);  // (B, M): hidden from every row
          for (int64_t i = 0; i < b; ++i) {
            for (int64_t j = 0; j < m; ++j) {
              if (hidden_everywhere[i][j].item<bool>()) CHECK(fast[2][i].select(1, j).abs().max().item<float>() == 0.0f);
            }
          }
        }
      }
    }
  }
}

TEST_CASE("the decoder's glimpse takes the fused backward only under DecoderArithmetic::Fast", "[models][fast]") {
  const auto* active = kernels::active_fast_attention();
  if (active == nullptr || active->glimpse_backward == nullptr) {
    NCO_SKIP(Missing::Tool, "no fused glimpse backward at this instruction set (it needs AVX2 + FMA or AVX-512)");
  }
  torch::manual_seed(23);
  const int64_t b = 3, p = 50, h = 8, d = 16, m = 51;
  const auto q_leaf = torch::randn({b, p, h, d}).requires_grad_();
  const auto keys_t = torch::randn({b, h, d, m}).requires_grad_();
  const auto values = torch::randn({b, h, m, d}).requires_grad_();
  const auto allowed = allowed_for_backward(b, p, m);
  const auto g = torch::randn({b, p, h * d});
  const Gradients official = official_gradients(q_leaf, keys_t, values, allowed, g);
  // Outside a training step's activation scope nothing is kept: the fast forward, and the fused
  // backward from the weights the fused forward recomputes, as in a step whose budget is spent.
  const Gradients fast = official_gradients(q_leaf, keys_t, values, allowed, g, DecoderArithmetic::Fast);
  const Gradients again = official_gradients(q_leaf, keys_t, values, allowed, g);
  CHECK(torch::equal(again.q, official.q));  // the official path is untouched by the other's run
  const torch::NoGradGuard no_grad;
  const auto q = q_leaf.detach().transpose(1, 2);
  const auto weights = torch::softmax(torch::matmul(q, keys_t.detach()) / 4 + additive_mask(allowed).unsqueeze(1), 3).contiguous();
  {
    const auto recomputed = fast_glimpse_with_weights(q, keys_t.detach(), values.detach(), additive_mask(allowed)).second;
    REQUIRE(recomputed.defined());
    const auto direct = fast_glimpse_backward(q, keys_t.detach(), values.detach(), recomputed, g);
    REQUIRE(direct.size() == 3);
    CHECK(torch::equal(fast.q, direct[0]));
    CHECK(torch::equal(fast.keys_t, direct[1]));
    CHECK(torch::equal(fast.values, direct[2]));
    // From the official weights instead, the fused backward is within its round-off bound of the
    // official one (the first test case, at every width); here, once more at a decoder shape.
    const auto from_official = fast_glimpse_backward(q, keys_t.detach(), values.detach(), weights, g);
    const Gradients bound = round_off_bound(q, keys_t.detach(), values.detach(), weights, g);
    check_within("dq", from_official[0], official.q, bound.q);
    check_within("dkeys_t", from_official[1], official.keys_t, bound.keys_t);
    check_within("dvalues", from_official[2], official.values, bound.values);
  }
  // Not the same bits: the fused path did run.
  CHECK_FALSE(torch::equal(fast.q, official.q));

  // Inside a training step's scope the weights are kept: the fused forward writes them out (the
  // official weights to the forward's round-off) and the fused backward starts from exactly those.
  {
    torch::GradMode::set_enabled(true);
    const SavedActivationBudget scope(int64_t{1} << 30);
    const Gradients kept = official_gradients(q_leaf, keys_t, values, allowed, g, DecoderArithmetic::Fast);
    CHECK(SavedActivationBudget::reserved() > 0);
    torch::GradMode::set_enabled(false);
    const auto [out, fast_weights] = fast_glimpse_with_weights(q, keys_t.detach(), values.detach(), additive_mask(allowed));
    REQUIRE(fast_weights.defined());
    CHECK(max_abs_difference(fast_weights, weights) <= 2e-6);  // weights are at most 1: the forward's bound
    const auto direct = fast_glimpse_backward(q, keys_t.detach(), values.detach(), fast_weights, g);
    REQUIRE(direct.size() == 3);
    CHECK(torch::equal(kept.q, direct[0]));
    CHECK(torch::equal(kept.keys_t, direct[1]));
    CHECK(torch::equal(kept.values, direct[2]));
  }
}

TEST_CASE("under DecoderArithmetic::Fast the glimpse's kept and recomputed weights give the same bits", "[models][fast]") {
  // Which steps keep their weights depends on the activation budget and, with shards on two
  // workers, on which shard reserves first: the numbers must not (determinism).
  const auto* active = kernels::active_fast_attention();
  if (active == nullptr || active->glimpse_backward == nullptr) {
    NCO_SKIP(Missing::Tool, "no fused glimpse backward at this instruction set (it needs AVX2 + FMA or AVX-512)");
  }
  torch::manual_seed(31);
  for (const int64_t m : {17, 51, 101}) {
    DYNAMIC_SECTION("M = " << m) {
      const int64_t b = 2, p = m - 1, h = 8, d = 16;
      const auto q_leaf = torch::randn({b, p, h, d}).requires_grad_();
      const auto keys_t = torch::randn({b, h, d, m}).requires_grad_();
      const auto values = torch::randn({b, h, m, d}).requires_grad_();
      const auto allowed = allowed_for_backward(b, p, m);
      const auto g = torch::randn({b, p, h * d});
      const auto run = [&](int64_t budget) {
        const SavedActivationBudget scope(budget);
        const auto q = q_leaf.transpose(1, 2);
        const auto out = glimpse(q, GlimpseKeys{keys_t, values}, NodeMask::of(allowed), DecoderArithmetic::Fast);
        const auto grads = torch::autograd::grad({out}, {q_leaf, keys_t, values}, {g});
        return std::make_pair(out.detach(), grads);
      };
      const auto [kept_out, kept] = run(int64_t{1} << 30);
      const auto [recomputed_out, recomputed] = run(0);
      CHECK(torch::equal(kept_out, recomputed_out));
      for (int i = 0; i < 3; ++i) CHECK(torch::equal(kept[i], recomputed[i]));
    }
  }
}

TEST_CASE("the encoders' self-attention under autograd takes the fused kernels only with train.fast_encoder", "[models][fast]") {
  const auto* active = kernels::active_fast_attention();
  if (active == nullptr || active->glimpse_backward == nullptr) {
    NCO_SKIP(Missing::Tool, "no fused glimpse backward at this instruction set (it needs AVX2 + FMA or AVX-512)");
  }
  torch::manual_seed(29);
  // Encoder shapes: every node is a query and a key; N + 1 around the kernels' 16-node registers.
  for (const int64_t n : {1, 17, 51, 101}) {
    DYNAMIC_SECTION("N + 1 = " << n) {
      const int64_t b = 3, h = 4, d = 16;
      // Leaves in the projection's layout (B, N, H, 16); the attention sees reshape_by_heads' view.
      const auto q_leaf = (torch::randn({b, n, h, d}) * 2).requires_grad_();
      const auto k_leaf = (torch::randn({b, n, h, d}) * 2).requires_grad_();
      const auto v_leaf = torch::randn({b, n, h, d}).requires_grad_();
      const auto g = torch::randn({b, n, h * d});
      const auto run = [&](DecoderArithmetic arithmetic, bool fused) {
        const auto out = self_attention(q_leaf.transpose(1, 2), k_leaf.transpose(1, 2), v_leaf.transpose(1, 2), arithmetic, fused);
        auto grads = torch::autograd::grad({out}, {q_leaf, k_leaf, v_leaf}, {g});
        return std::make_pair(out.detach(), grads);
      };
      const auto [official_out, official] = run(DecoderArithmetic::Official, false);
      // Fast without the switch, or the switch without Fast: the official bits under autograd.
      const auto [fast_only_out, fast_only] = run(DecoderArithmetic::Fast, false);
      const auto [switch_only_out, switch_only] = run(DecoderArithmetic::Official, true);
      CHECK(torch::equal(fast_only_out, official_out));
      CHECK(torch::equal(switch_only_out, official_out));
      for (int i = 0; i < 3; ++i) {
        CHECK(torch::equal(fast_only[i], official[i]));
        CHECK(torch::equal(switch_only[i], official[i]));
      }
      // Both: the fused forward (the glimpse's forward bound, 2e-6 of the largest value) and the
      // fused backward (the glimpse's gradient bound, in the glimpse's layouts: keys transposed).
      const auto [fused_out, fused] = run(DecoderArithmetic::Fast, true);
      CHECK((fused_out - official_out).abs().max().item<double>() <= 2e-6 * std::max(1.0, v_leaf.abs().max().item<double>()));
      const torch::NoGradGuard no_grad;
      const auto q = q_leaf.detach().transpose(1, 2), keys_t = k_leaf.detach().permute({0, 2, 3, 1}).contiguous();
      const auto values = v_leaf.detach().transpose(1, 2).contiguous();
      const auto weights = torch::softmax(torch::matmul(q, keys_t) / 4, 3).contiguous();
      const Gradients bound = round_off_bound(q, keys_t, values, weights, g);
      check_within("dq", fused[0].transpose(1, 2), official[0].transpose(1, 2), bound.q);
      check_within("dk", fused[1].permute({0, 2, 3, 1}), official[1].permute({0, 2, 3, 1}), bound.keys_t);
      check_within("dv", fused[2].transpose(1, 2), official[2].transpose(1, 2), bound.values);
      if (n > 1) CHECK_FALSE(torch::equal(fused[0], official[0]));  // the fused path did run
    }
  }
}

TEST_CASE("keys laid out once per rollout for the fused backward give the per-call layouts' bits", "[models][fast]") {
  // The decoder prepares the fused backward's operands once per rollout (prepare_glimpse_keys(...,
  // true)); the encoders' self-attention lays them out per call. Several decoding steps read the
  // same prepared keys, as in a rollout: every output and gradient must be the same bits either way.
  if (!fused_backward_available()) NCO_SKIP(Missing::Tool, "no fused glimpse backward at this instruction set (it needs AVX2 + FMA or AVX-512)");
  torch::manual_seed(37);
  const int64_t b = 2, p = 20, h = 8, d = 16, m = 51, steps = 3;
  const auto k_leaf = torch::randn({b, m, h, d}).requires_grad_();
  const auto v_leaf = torch::randn({b, m, h, d}).requires_grad_();
  std::vector<at::Tensor> queries, masks, grads;
  for (int64_t s = 0; s < steps; ++s) {
    queries.push_back(torch::randn({b, p, h, d}).requires_grad_());
    masks.push_back(allowed_for_backward(b, p, m));
    grads.push_back(torch::randn({b, p, h * d}));
  }
  const auto run = [&](bool once_per_rollout) {
    const auto keys = prepare_glimpse_keys(k_leaf.transpose(1, 2), v_leaf.transpose(1, 2), once_per_rollout);
    CHECK(keys.backward_values_t.defined() == once_per_rollout);
    std::vector<at::Tensor> outs;
    for (int64_t s = 0; s < steps; ++s) {
      outs.push_back(glimpse(queries[s].transpose(1, 2), keys, NodeMask::of(masks[s]), DecoderArithmetic::Fast));
    }
    std::vector<at::Tensor> inputs{k_leaf, v_leaf};
    inputs.insert(inputs.end(), queries.begin(), queries.end());
    auto g = torch::autograd::grad(outs, inputs, grads);
    for (const auto& out : outs) g.push_back(out.detach());
    return g;
  };
  const auto per_call = run(false), once = run(true);
  REQUIRE(per_call.size() == once.size());
  for (std::size_t i = 0; i < once.size(); ++i) {
    INFO("tensor " << i << " (k, v, then the steps' queries, then the outputs)");
    CHECK(torch::equal(per_call[i], once[i]));
  }
  // Not only the same bits as each other: the fused kernels ran (not the official backward).
  const auto official = [&] {
    const auto keys = prepare_glimpse_keys(k_leaf.transpose(1, 2), v_leaf.transpose(1, 2));
    std::vector<at::Tensor> outs;
    for (int64_t s = 0; s < steps; ++s) outs.push_back(glimpse(queries[s].transpose(1, 2), keys, NodeMask::of(masks[s])));
    return torch::autograd::grad(outs, {v_leaf}, grads)[0];
  }();
  CHECK_FALSE(torch::equal(official, once[1]));
}

TEST_CASE("the fused glimpse backward gives the same bits at AVX2 + FMA and at AVX-512", "[models][fast]") {
  // One source compiled into both units (glimpse_backward_impl.h): each sum over the same terms in
  // the same order with the same fused multiply-adds, whatever the register tiles and widths, so a
  // training step's backward does not depend on which of the two the CPU has.
  const auto* avx2 = kernels::fast_attention_kernels(kernels::Isa::Avx2);
  const auto* avx512 = kernels::fast_attention_kernels(kernels::Isa::Avx512);
  if (avx2 == nullptr || avx512 == nullptr || avx2->glimpse_backward == nullptr || avx512->glimpse_backward == nullptr) {
    NCO_SKIP(Missing::Tool, "this CPU does not run both the AVX2 and the AVX-512 glimpse backward");
  }
  torch::manual_seed(41);
  for (const int64_t m : {1, 5, 16, 17, 33, 51, 101}) {
    for (const int64_t p : {1, 3, 20, 50}) {
      DYNAMIC_SECTION("M = " << m << ", P = " << p) {
        const int64_t b = 2, h = 4, d = 16;
        const auto q = (torch::randn({b, p, h, d}) * 2).transpose(1, 2);  // reshape_by_heads' layout
        const auto keys_t = torch::randn({b, h, d, m}) * 2;
        const auto values = torch::randn({b, h, m, d});
        const auto allowed = allowed_for_backward(b, p, m);
        const auto weights = torch::softmax(torch::matmul(q, keys_t) / 4 + additive_mask(allowed).unsqueeze(1), 3).contiguous();
        const auto g = torch::randn({b, p, h * d});
        const auto operands = glimpse_backward_operands(keys_t, values);
        const auto at_avx2 = fast_glimpse_backward(q, operands, weights, g, avx2);
        const auto at_avx512 = fast_glimpse_backward(q, operands, weights, g, avx512);
        REQUIRE(at_avx2.size() == 3);
        REQUIRE(at_avx512.size() == 3);
        for (int i = 0; i < 3; ++i) CHECK(torch::equal(at_avx2[i], at_avx512[i]));
      }
    }
  }
}

TEST_CASE("the fused glimpse backward reads the kept or recomputed weights' padded rows in place, with the copied rows' bits", "[models][fast]") {
  // The forward keeps its weights in the backward's padded rows (zero beyond the width) so that the
  // backward reads them where they are; from the same weights made contiguous it copies them into
  // such rows first. Both must give the same bits, at every instruction set and at widths with and
  // without padding; and the query's gradient comes in the layout the heads were cut from.
  bool ran = false;
  for (const auto isa : {kernels::Isa::Avx2, kernels::Isa::Avx512}) {
    const auto* k = kernels::fast_attention_kernels(isa);
    if (k == nullptr || k->glimpse_backward == nullptr) continue;
    ran = true;
    torch::manual_seed(43);
    for (const int64_t m : {1, 17, 32, 40, 51, 64, 101}) {
      DYNAMIC_SECTION(kernels::isa_name(isa) << ", M = " << m) {
        const int64_t b = 2, h = 4, p = 9, d = 16;
        const auto q = (torch::randn({b, p, h, d}) * 2).transpose(1, 2);
        const auto keys_t = torch::randn({b, h, d, m}) * 2;
        const auto values = torch::randn({b, h, m, d});
        const auto allowed = allowed_for_backward(b, p, m);
        const auto [out, kept] = fast_glimpse_with_weights(q, keys_t, values, additive_mask(allowed), k);
        REQUIRE(kept.defined());
        const int64_t row = k->glimpse_weights_stride(m);
        CHECK(kept.stride(2) == row);
        CHECK(row % 16 == 0);
        // The padding the backward relies on: every float beyond the width is exactly 0.
        const auto full = kept.as_strided({b, h, p, row}, {h * p * row, p * row, row, 1});
        if (row > m) CHECK(torch::equal(full.narrow(3, m, row - m), torch::zeros({b, h, p, row - m})));
        const auto g = torch::randn({b, p, h * d});
        const auto operands = glimpse_backward_operands(keys_t, values);
        const auto in_place = fast_glimpse_backward(q, operands, kept, g, k);
        const auto copied = fast_glimpse_backward(q, operands, kept.contiguous(), g, k);
        REQUIRE(in_place.size() == 3);
        REQUIRE(copied.size() == 3);
        for (int i = 0; i < 3; ++i) CHECK(torch::equal(in_place[i], copied[i]));
        // A backward that did not keep them recomputes the weights alone: the same bits, padding
        // and all (its gradients are the kept weights' gradients).
        const auto recomputed = fast_glimpse_weights(q, keys_t, values, additive_mask(allowed), k);
        REQUIRE(recomputed.defined());
        CHECK(recomputed.stride(2) == row);
        CHECK(torch::equal(recomputed, kept));
        const auto from_recomputed = fast_glimpse_backward(q, operands, recomputed, g, k);
        REQUIRE(from_recomputed.size() == 3);
        for (int i = 0; i < 3; ++i) CHECK(torch::equal(from_recomputed[i], in_place[i]));
        CHECK(in_place[0].sizes() == q.sizes());
        CHECK(in_place[0].transpose(1, 2).is_contiguous());
      }
    }
  }
  if (!ran) NCO_SKIP(Missing::Tool, "no fused glimpse backward at any instruction set on this CPU");
}

namespace {

// The pointer's score gradient ds = p (g - S) c (1 - t^2) / sqrt(d), S = sum_j g_j p_j, exactly
// (in double) from the probabilities p and tanh t the kernel is handed, and a bound on the
// kernel's float error from the arithmetic: S is a sum of M products (at most M + 1 roundings of
// the running magnitude sum_j |g_j p_j|); g - S one rounding; then four products (the scale
// clip / sqrt(d) rounded once, (1 - t^2) by one fused multiply-add), each one rounding of the result.
std::pair<at::Tensor, at::Tensor> exact_pointer_score_gradient(const at::Tensor& p, const at::Tensor& t, const at::Tensor& g,
                                                               double clip, int64_t d) {
  const auto P = p.to(torch::kDouble), T = t.to(torch::kDouble), G = g.to(torch::kDouble);
  const int64_t m = p.size(2);
  const double factor = clip / std::sqrt(static_cast<double>(d));
  const auto s = (G * P).sum(2, true);
  const auto ds = P * (G - s) * factor * (1 - T * T);
  const auto err_s = static_cast<double>(m + 1) * kU * (G * P).abs().sum(2, true);
  const auto bound = P.abs() * factor * (1 - T * T).abs() * (err_s + kU * (G - s).abs()) + 6 * kU * ds.abs();
  return {ds, bound};
}

}  // namespace

TEST_CASE("the fused pointer backward gives the exact score gradient to float round-off at every instruction set",
          "[models][fast]") {
  std::vector<std::pair<const char*, const kernels::FastAttentionKernels*>> sets;
  for (const auto isa : {kernels::Isa::Avx2, kernels::Isa::Avx512}) {
    if (const auto* k = kernels::fast_attention_kernels(isa)) sets.emplace_back(kernels::isa_name(isa), k);
  }
  if (sets.empty()) NCO_SKIP(Missing::Tool, "no fast kernels at this instruction set (AVX2 or AVX-512 needed)");
  torch::NoGradGuard no_grad;
  torch::manual_seed(43);
  for (const int64_t m : {1, 5, 16, 17, 51, 101}) {
    for (const int64_t p : {1, 7, 50}) {
      DYNAMIC_SECTION("M = " << m << ", P = " << p) {
        const int64_t b = 2, d = 128;
        const auto state = torch::randn({b, p, d});
        const auto keys = torch::randn({b, d, m}) * 1.5;
        const auto allowed = allowed_for_backward(b, p, m);
        const auto g = torch::randn({b, p, m});
        // The forward's probabilities and tanh, from the fast kernel itself (what training keeps).
        const auto fwd = fast_pointer_saving(state, keys, {}, additive_mask(allowed), 10.0, true);
        REQUIRE(fwd.tanh.defined());
        CHECK(torch::equal(fwd.probs, fast_pointer(state, keys, {}, additive_mask(allowed), 10.0)));
        const auto [exact, bound] = exact_pointer_score_gradient(fwd.probs, fwd.tanh, g, 10.0, d);
        for (const auto& [isa, k] : sets) {
          const auto got = fast_pointer_score_gradient(fwd.probs, fwd.tanh, g, 10.0, d, k);
          REQUIRE(got.defined());
          const auto excess = ((got.to(torch::kDouble) - exact).abs() - bound).max().item<double>();
          INFO(isa << ": max |fused - exact| = " << (got.to(torch::kDouble) - exact).abs().max().item<double>());
          CHECK(excess <= 0);
          // A masked node's probability is exactly 0, and so is its gradient.
          CHECK((got.masked_select(~allowed) == 0).all().item<bool>());
        }
      }
    }
  }
}

TEST_CASE("the pointer under autograd takes the fused kernels only with fast_under_autograd, kept or recomputed alike",
          "[models][fast]") {
  if (!fast_attention_available()) NCO_SKIP(Missing::Tool, "no fast kernels at this instruction set (AVX2 or AVX-512 needed)");
  torch::manual_seed(47);
  const int64_t b = 3, p = 50, d = 128, m = 51;
  const auto state = torch::randn({b, p, d}).requires_grad_();
  const auto keys = (torch::randn({b, d, m}) * 1.5).requires_grad_();
  const auto bias = torch::randn({b, 1, m}).requires_grad_();
  const auto allowed = allowed_for_backward(b, p, m);
  const auto g = torch::randn({b, p, m});
  const auto grads = [&](DecoderArithmetic arithmetic, bool fused) {
    const auto out = pointer_probs(state, keys, NodeMask::of(allowed), 10.0, bias, arithmetic, fused);
    auto gr = torch::autograd::grad({out}, {state, keys, bias}, {g});
    gr.insert(gr.begin(), out.detach());
    return gr;
  };
  const auto official = grads(DecoderArithmetic::Official, false);
  // train.fast_attention without train.fast_pointer: the official pointer, bit for bit.
  const auto fast_glimpse_only = grads(DecoderArithmetic::Fast, false);
  for (int i = 0; i < 4; ++i) CHECK(torch::equal(fast_glimpse_only[i], official[i]));
  // With it: the fused forward and backward; outside a step's scope nothing is kept (the backward
  // runs the forward kernel again), inside it the tanh and probabilities are: the same bits.
  const auto recomputed = grads(DecoderArithmetic::Fast, true);
  std::vector<at::Tensor> kept;
  {
    const SavedActivationBudget scope(int64_t{1} << 30);
    kept = grads(DecoderArithmetic::Fast, true);
    CHECK(SavedActivationBudget::reserved() > 0);
  }
  for (int i = 0; i < 4; ++i) CHECK(torch::equal(kept[i], recomputed[i]));
  // What the pieces give by hand: the kernel's probabilities, its score gradient, two products.
  {
    const torch::NoGradGuard no_grad;
    const auto fwd = fast_pointer_saving(state.detach(), keys.detach(), bias.detach(), additive_mask(allowed), 10.0, true);
    CHECK(torch::equal(recomputed[0], fwd.probs));
    const auto ds = fast_pointer_score_gradient(fwd.probs, fwd.tanh, g, 10.0, d);
    CHECK(torch::equal(recomputed[1], torch::bmm(ds, keys.detach().transpose(1, 2))));
    CHECK(torch::equal(recomputed[3], ds.sum(1, true)));
  }
  // Not the official bits, the same function: the probabilities within the forward's bound (the
  // fast pointer test's), and not equal (else this test could not tell the paths apart).
  CHECK_FALSE(torch::equal(recomputed[1], official[1]));
  CHECK(max_abs_difference(recomputed[0], official[0]) <= 2e-6);
}
