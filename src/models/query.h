// The decoder query strategy of the seed paper as two orthogonal choices:
//   * the attention mask of the decoder's glimpse: `feasible` (PRE: visited and currently
//     infeasible nodes hidden) or `unvisited` (FGE: only visited nodes hidden);
//   * the context module building the query from h_C = [h_last, C_t]: `concat` (the original
//     W_q h_C), `carm` (constraint-conditioned modulation with a residual), `pre_linear`,
//     `post_linear` (the paper's parameter-matched ablations).
// PRE, FGE and CARM are presets of the two; every final probability still masks infeasible nodes.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <torch/nn/module.h>

#include "catalog/model_config.h"

namespace nco::model {

/// What a context module hands the decoder at one step.
struct QueryParts {
  at::Tensor query;     ///< (B, P, d) before the split into heads
  at::Tensor residual;  ///< (B, P, d) added to the attention output, or undefined
};

/// A context module. Its layers are registered on the owning decoder (so that the original
/// strategy keeps the official parameter names, e.g. decoder.Wq_last).
class ContextModule {
 public:
  virtual ~ContextModule() = default;
  /// h_last (B, P, d), context C_t (B, P, m).
  virtual QueryParts query(const at::Tensor& h_last, const at::Tensor& context) = 0;
  /// Applied to the attention output (after its output projection) before residuals.
  virtual at::Tensor refine(const at::Tensor& attention_out) { return attention_out; }

  /// Factored decoding (DecoderImpl::set_factored): the module may apply its first layer's map
  /// of h_last to all N+1 node embeddings (B, N+1, d) once per rollout (NodeSplitLinear);
  /// undefined returns it to the per-step product.
  virtual void prepare_nodes(const at::Tensor& encoded) { (void)encoded; }
  /// query() at the current nodes (B, P) of `encoded`, from the prepared rows where prepared.
  virtual QueryParts query_at(const at::Tensor& encoded, const at::Tensor& nodes, const at::Tensor& context);
  /// Whether the state the pointer scores the nodes with is the attention output after its
  /// projection as it is (no refinement, no residual): then a dense projection can be folded
  /// into the pointer's keys.
  virtual bool passes_attention_through() const { return false; }
};

/// The names a codebase gives the query projection: of [h_last, C_t] (the original query), and
/// of the d -> d projection that replaces it behind CARM or PreLinear.
struct QueryNames {
  std::string concat = "Wq_last";   ///< POMO family; RL4CO: "project_context"
  std::string projected = "Wq";     ///< POMO family; RL4CO: "project_context" (now d -> d)
};

using ContextModuleFactory = std::function<std::unique_ptr<ContextModule>(
    torch::nn::Module& owner, int64_t dim, int64_t context_width, const QueryNames& names)>;

/// Builds the named context module on `owner`. Throws ConfigError listing the known names.
std::unique_ptr<ContextModule> make_context_module(const std::string& name, torch::nn::Module& owner, int64_t dim,
                                                   int64_t context_width, const QueryNames& names = {});

}  // namespace nco::model
