#include "models/fast_decoder.h"

#include <ATen/ATen.h>
#include <ATen/record_function.h>

#include <vector>

#include "models/kernels/cpu_isa.h"
#include "models/kernels/fast_attention.h"

namespace nco::model {

namespace {

constexpr int64_t kHeadWidth = 16;  // one AVX-512 register, two AVX2 ones

bool floats(std::initializer_list<const at::Tensor*> tensors) {
  for (const auto* t : tensors) {
    if (t->scalar_type() != at::kFloat) return false;
  }
  return true;
}

}  // namespace

bool fast_attention_available() { return kernels::active_fast_attention() != nullptr; }

bool fused_backward_available() {
  const auto* k = kernels::active_fast_attention();
  return k != nullptr && k->glimpse_backward != nullptr;
}

std::string active_isa_name() { return kernels::isa_name(kernels::active_isa()); }

std::string describe_decoder_arithmetic(bool fast) {
  const std::string isa = active_isa_name();
  if (fast && fast_attention_available()) {
    return "fast attention (nco's " + isa + " glimpse, pointer and encoder self-attention; a shape they do not cover, "
           "e.g. heads of 8, runs the official operations), instruction set " + isa;
  }
  if (fast) return "the official operations: eval.fast_attention needs avx2 or avx512, the instruction set here is " + isa;
  return "the official operations at the official code's bits, instruction set " + isa;
}

std::string describe_training_arithmetic(bool fast_attention, bool fast_encoder, bool fast_pointer) {
  const std::string isa = active_isa_name();
  const auto* kernels = kernels::active_fast_attention();
  if (!fast_attention) return "the official operations (train.fast_attention false), instruction set " + isa;
  if (kernels == nullptr) return "the official operations: train.fast_attention needs avx2 or avx512, the instruction set here is " + isa;
  const std::string passes = kernels->glimpse_backward != nullptr ? "forward and backward" : "forward (its backward the official operations: no fused one at this instruction set)";
  return "the glimpse's fused kernels, " + passes +
         (fast_encoder ? "; the encoders' self-attention likewise (train.fast_encoder)" : "") +
         (fast_pointer ? "; the pointer likewise, except MVMoE's mixture pointer (train.fast_pointer)" : "") +
         " (heads 16 wide; other shapes run the official operations), instruction set " + isa;
}

namespace {

// The row length of kept weights with kernels k: the backward's padded row where k says one.
int64_t weights_row(const kernels::FastAttentionKernels* k, int64_t m) {
  return k != nullptr && k->glimpse_weights_stride != nullptr ? k->glimpse_weights_stride(m) : m;
}

// fast_glimpse, and where `weights` is given its attention weights (B, H, P, M) into it; without
// `output` the weights alone (then an undefined tensor is returned where the kernel ran, and
// `weights` is left undefined where it did not).
at::Tensor run_fast_glimpse(const at::Tensor& q, const at::Tensor& keys_t, const at::Tensor& values, const at::Tensor& mask,
                            const kernels::FastAttentionKernels* with, at::Tensor* weights, bool output = true) {
  const kernels::FastAttentionKernels* k = with != nullptr ? with : kernels::active_fast_attention();
  if (k == nullptr || q.dim() != 4 || keys_t.dim() != 4 || values.dim() != 4 || mask.dim() != 3) return {};
  const int64_t b = q.size(0), h = q.size(1), p = q.size(2), d = q.size(3), m = keys_t.size(3);
  const bool shapes = d == kHeadWidth && keys_t.size(0) == b && keys_t.size(1) == h && keys_t.size(2) == d &&
                      values.size(0) == b && values.size(1) == h && values.size(2) == m && values.size(3) == d &&
                      mask.size(0) == b && mask.size(1) == p && mask.size(2) == m && m > 0 && p > 0;
  // The mask: one per instance, or one for every instance (expanded over the batch, stride 0).
  const bool mask_layout = mask.is_contiguous() || (mask.stride(0) == 0 && mask.select(0, 0).is_contiguous());
  const bool layouts = q.stride(3) == 1 && keys_t.is_contiguous() && values.is_contiguous() && mask_layout;
  if (!shapes || !layouts || !floats({&q, &keys_t, &values, &mask})) return {};
  RECORD_FUNCTION("nco::fast_glimpse", std::vector<c10::IValue>({q, keys_t, values}));
  auto out = output ? at::empty({b, p, h * d}, q.options()) : at::Tensor();
  // Kept weights in the backward's padded rows (zero beyond m), which it then reads in place.
  const int64_t weights_stride = weights_row(k, m);
  at::Tensor padded_weights;
  if (weights != nullptr) {
    padded_weights = at::empty({b, h, p, weights_stride}, q.options());
    *weights = weights_stride == m ? padded_weights : padded_weights.narrow(3, 0, m);
  }
  const float* q_data = q.data_ptr<float>();
  // The kernel's block of attention weights: allocated here, not in the kernel units.
  thread_local std::vector<float> workspace;
  workspace.resize(static_cast<std::size_t>(k->glimpse_workspace(m)));
  // Instance i's operands by pointer arithmetic (indexing a tensor per instance would make four
  // views per instance and decoding step: 8 % of an evaluation's time at N = 50).
  const float* keys_data = keys_t.data_ptr<float>();
  const float* values_data = values.data_ptr<float>();
  const float* mask_data = mask.data_ptr<float>();
  float* out_data = output ? out.data_ptr<float>() : nullptr;
  float* weights_data = weights != nullptr ? padded_weights.data_ptr<float>() : nullptr;
  for (int64_t i = 0; i < b; ++i) {
    k->glimpse(q_data + i * q.stride(0), q.stride(1), q.stride(2), keys_data + i * keys_t.stride(0),
               values_data + i * values.stride(0), mask_data + i * mask.stride(0), h, p, m, workspace.data(),
               output ? out_data + i * out.stride(0) : nullptr,
               weights_data != nullptr ? weights_data + i * h * p * weights_stride : nullptr, weights_stride);
  }
  return out;
}

}  // namespace

at::Tensor fast_glimpse(const at::Tensor& q, const at::Tensor& keys_t, const at::Tensor& values, const at::Tensor& mask,
                        const kernels::FastAttentionKernels* with) {
  return run_fast_glimpse(q, keys_t, values, mask, with, nullptr);
}

std::pair<at::Tensor, at::Tensor> fast_glimpse_with_weights(const at::Tensor& q, const at::Tensor& keys_t,
                                                            const at::Tensor& values, const at::Tensor& mask,
                                                            const kernels::FastAttentionKernels* with) {
  at::Tensor weights;
  auto out = run_fast_glimpse(q, keys_t, values, mask, with, &weights);
  if (!out.defined()) return {};
  return {out, weights};
}

int64_t fast_glimpse_weights_row(int64_t m) { return weights_row(kernels::active_fast_attention(), m); }

at::Tensor fast_glimpse_weights(const at::Tensor& q, const at::Tensor& keys_t, const at::Tensor& values, const at::Tensor& mask,
                                const kernels::FastAttentionKernels* with) {
  at::Tensor weights;
  run_fast_glimpse(q, keys_t, values, mask, with, &weights, /*output=*/false);
  return weights;
}

GlimpseBackwardOperands glimpse_backward_operands(const at::Tensor& keys_t, const at::Tensor& values) {
  return {keys_t.detach().transpose(2, 3).contiguous(), values.transpose(2, 3).contiguous()};
}

std::vector<at::Tensor> fast_glimpse_backward(const at::Tensor& q, const GlimpseBackwardOperands& operands,
                                              const at::Tensor& weights, const at::Tensor& grad_out,
                                              const kernels::FastAttentionKernels* with) {
  const kernels::FastAttentionKernels* k = with != nullptr ? with : kernels::active_fast_attention();
  const at::Tensor& keys = operands.keys;
  const at::Tensor& values_t = operands.values_t;
  if (k == nullptr || k->glimpse_backward == nullptr || !keys.defined() || !values_t.defined() || q.dim() != 4 ||
      keys.dim() != 4 || values_t.dim() != 4 || weights.dim() != 4 || grad_out.dim() != 3) {
    return {};
  }
  const int64_t b = q.size(0), h = q.size(1), p = q.size(2), d = q.size(3), m = keys.size(2);
  const bool shapes = d == kHeadWidth && keys.size(0) == b && keys.size(1) == h && keys.size(3) == d &&
                      values_t.size(0) == b && values_t.size(1) == h && values_t.size(2) == d && values_t.size(3) == m &&
                      weights.size(0) == b && weights.size(1) == h && weights.size(2) == p && weights.size(3) == m &&
                      grad_out.size(0) == b && grad_out.size(1) == p && grad_out.size(2) == h * d && m > 0 && p > 0;
  // The weights contiguous, or in rows padded as fast_glimpse_with_weights writes them.
  const int64_t weights_stride = weights.stride(2);
  const bool weights_layout = weights.stride(3) == 1 && weights_stride >= m && weights.stride(1) == p * weights_stride &&
                              weights.stride(0) == h * p * weights_stride;
  const bool layouts = q.stride(3) == 1 && keys.is_contiguous() && values_t.is_contiguous() && weights_layout &&
                       grad_out.is_contiguous();
  if (!shapes || !layouts || !floats({&q, &keys, &values_t, &weights, &grad_out})) return {};
  // values_t (B, H, 16, M) second: the FLOP counter reads q k^T's shape from the first two.
  RECORD_FUNCTION("nco::fast_glimpse_backward", std::vector<c10::IValue>({q, values_t, keys}));
  auto grad_q = at::empty({b, p, h, d}, q.options());
  auto grad_keys_t = at::empty_like(values_t);
  auto grad_values_t = at::empty_like(values_t);
  thread_local std::vector<float> workspace;
  workspace.resize(static_cast<std::size_t>(k->glimpse_backward_workspace(p, m)));
  const float* q_data = q.data_ptr<float>();
  const float* keys_data = keys.data_ptr<float>();
  const float* values_t_data = values_t.data_ptr<float>();
  const float* weights_data = weights.data_ptr<float>();
  const float* grad_out_data = grad_out.data_ptr<float>();
  float* grad_q_data = grad_q.data_ptr<float>();
  float* grad_keys_data = grad_keys_t.data_ptr<float>();
  float* grad_values_data = grad_values_t.data_ptr<float>();
  for (int64_t i = 0; i < b; ++i) {
    k->glimpse_backward(q_data + i * q.stride(0), q.stride(1), q.stride(2), keys_data + i * keys.stride(0),
                        values_t_data + i * values_t.stride(0), weights_data + i * weights.stride(0), weights_stride,
                        grad_out_data + i * grad_out.stride(0), h, p, m, workspace.data(), grad_q_data + i * grad_q.stride(0),
                        grad_keys_data + i * grad_keys_t.stride(0), grad_values_data + i * grad_values_t.stride(0));
  }
  return {grad_q.transpose(1, 2), grad_keys_t, grad_values_t};
}

std::vector<at::Tensor> fast_glimpse_backward(const at::Tensor& q, const at::Tensor& keys_t, const at::Tensor& values,
                                              const at::Tensor& weights, const at::Tensor& grad_out,
                                              const kernels::FastAttentionKernels* with) {
  if (keys_t.dim() != 4 || values.dim() != 4) return {};
  auto g = fast_glimpse_backward(q, glimpse_backward_operands(keys_t.detach(), values.detach()), weights, grad_out, with);
  if (!g.empty()) g[2] = g[2].transpose(2, 3).contiguous();
  return g;
}

FastPointer fast_pointer_saving(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& node_bias,
                                const at::Tensor& mask, double clip, bool keep_tanh, const kernels::FastAttentionKernels* with) {
  const kernels::FastAttentionKernels* kernel = with != nullptr ? with : kernels::active_fast_attention();
  if (kernel == nullptr || state.dim() != 3 || keys.dim() != 3 || mask.dim() != 3) return {};
  const int64_t b = state.size(0), p = state.size(1), d = state.size(2), m = keys.size(2);
  const bool keys_rows = keys.stride(2) == 1;
  const bool keys_transposed = keys.stride(1) == 1 && keys.stride(2) == d && keys.stride(0) == m * d;
  const bool shapes = d % kHeadWidth == 0 && d > 0 && keys.size(0) == b && keys.size(1) == d && mask.size(0) == b &&
                      mask.size(1) == p && mask.size(2) == m && m > 0 && p > 0 &&
                      (!node_bias.defined() || (node_bias.dim() == 3 && node_bias.size(0) == b && node_bias.size(1) == 1 &&
                                                node_bias.size(2) == m && node_bias.is_contiguous() &&
                                                node_bias.scalar_type() == at::kFloat));
  const bool layouts = state.is_contiguous() && (keys_rows || keys_transposed) && mask.is_contiguous();
  if (!shapes || !layouts || !floats({&state, &keys, &mask})) return {};
  RECORD_FUNCTION("nco::fast_pointer", std::vector<c10::IValue>({state, keys}));
  FastPointer out;
  out.probs = at::empty({b, p, m}, state.options());
  if (keep_tanh) out.tanh = at::empty({b, p, m}, state.options());
  // The kernel reads the keys along the nodes: a transposed operand is copied once per call (d x M
  // floats per instance, against the d x M x P multiply-adds that read it).
  const at::Tensor k = keys_rows ? keys : keys.contiguous();
  const float* state_data = state.data_ptr<float>();
  const float* keys_data = k.data_ptr<float>();
  const float* bias_data = node_bias.defined() ? node_bias.data_ptr<float>() : nullptr;
  const float* mask_data = mask.data_ptr<float>();
  float* probs_data = out.probs.data_ptr<float>();
  float* tanh_data = keep_tanh ? out.tanh.data_ptr<float>() : nullptr;
  for (int64_t i = 0; i < b; ++i) {
    kernel->pointer(state_data + i * state.stride(0), p, d, keys_data + i * k.stride(0), k.stride(1),
                    bias_data != nullptr ? bias_data + i * node_bias.stride(0) : nullptr, mask_data + i * mask.stride(0), m,
                    static_cast<float>(clip), probs_data + i * p * m, tanh_data != nullptr ? tanh_data + i * p * m : nullptr);
  }
  return out;
}

at::Tensor fast_pointer(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& node_bias, const at::Tensor& mask,
                        double clip, const kernels::FastAttentionKernels* with) {
  return fast_pointer_saving(state, keys, node_bias, mask, clip, false, with).probs;
}

at::Tensor fast_pointer_score_gradient(const at::Tensor& probs, const at::Tensor& tanh, const at::Tensor& grad, double clip,
                                       int64_t d, const kernels::FastAttentionKernels* with) {
  const kernels::FastAttentionKernels* kernel = with != nullptr ? with : kernels::active_fast_attention();
  if (kernel == nullptr || probs.dim() != 3 || tanh.sizes() != probs.sizes() || grad.sizes() != probs.sizes()) return {};
  if (!probs.is_contiguous() || !tanh.is_contiguous() || !grad.is_contiguous() || !floats({&probs, &tanh, &grad})) return {};
  RECORD_FUNCTION("nco::fast_pointer_backward", std::vector<c10::IValue>({probs, grad}));
  auto out = at::empty_like(probs);
  const int64_t m = probs.size(2);
  kernel->pointer_backward(probs.data_ptr<float>(), tanh.data_ptr<float>(), grad.data_ptr<float>(), probs.numel() / m, m,
                           static_cast<float>(clip), d, out.data_ptr<float>());
  return out;
}

}  // namespace nco::model
