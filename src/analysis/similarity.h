// The paper's state-embedding analysis: the Gaussian similarity
//     S(ĥ_C^t, h_i) = exp(-γ ||ĥ_C^t - h_i||²)
// between the decoder's state embedding at step t and every node embedding h_i of H^(L), along a
// model's own greedy tour. ĥ_C^t is the vector the pointer scores the nodes with (the combined
// glimpse heads after the strategy's context module, CARM's residual, ReLD's identity mapping
// and feed-forward: DecoderImpl::last_state()); H^(L) is the encoder output
// (RoutingModelImpl::node_embeddings()).
//
// similarity_matrix() gives the paper's heatmap of one instance, similarity_statistics() the
// per-instance scalars that turn the pictures into numbers (the mean over the decoding steps).
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include <ATen/core/Tensor.h>

#include "envs/env.h"
#include "envs/instance.h"
#include "models/model.h"

namespace nco::train {

/// S between every trajectory's state (B, P, d) and every node of its instance (B, N+1, d):
/// (B, P, N+1), computed from the differences (no |a|² + |b|² - 2ab round-off).
at::Tensor gaussian_similarity(const at::Tensor& state, const at::Tensor& nodes, double gamma);

/// Per instance, the POMO trajectory with the shortest tour of `cost` (B, P): the first of equals.
std::vector<int64_t> best_starts(const at::Tensor& cost);

struct SimilarityOptions {
  double gamma = 2e-3;
  /// The POMO trajectory to follow (index into the starts); -1: the one with the shortest tour.
  int64_t start = -1;
  EnvOptions env;      ///< POMO size, cost rounding of the dataset
  uint64_t seed = 2024;  ///< draws the model makes while decoding (MVMoE-L's branch choice)
};

/// The heatmap of one instance: both axes are the customers in the order the tour visits them
/// (depot returns dropped).
struct SimilarityMatrix {
  int64_t start = 0;               ///< the POMO trajectory followed
  double cost = 0.0;               ///< its tour length
  std::vector<int64_t> tour;       ///< the nodes visited after the initial depot, depot returns included
  std::vector<int64_t> customers;  ///< the n customers in visiting order
  /// n x n, row-major. Row t: the state of the decoding step that chose customers[t]; column j:
  /// customers[j]. NaN where customers[j] was already visited (j < t), and in all of row 0: the
  /// POMO start is forced, no state chooses it.
  std::vector<double> values;

  int64_t n() const { return static_cast<int64_t>(customers.size()); }
  double at(int64_t row, int64_t col) const { return values[static_cast<std::size_t>(row * n() + col)]; }
};

/// Decodes `instance` (one instance) greedily from every POMO start in eval mode, follows
/// options.start (or the best start) and returns its matrix.
SimilarityMatrix similarity_matrix(model::RoutingModelImpl& model, const Instance& instance, const SimilarityOptions& options);

/// Per instance, along the best POMO tour, averaged over the decoding steps that choose a
/// customer (each step weighs the same). NaN where no step had such nodes.
struct SimilarityStats {
  double unvisited = std::numeric_limits<double>::quiet_NaN();  ///< mean S over the unvisited customers
  double chosen = std::numeric_limits<double>::quiet_NaN();     ///< S of the customer chosen next
  double chosen_rank = std::numeric_limits<double>::quiet_NaN();  ///< its rank among the unvisited by S (1 = most similar)
  /// (rank - 1) / (unvisited - 1): 0 = the most similar unvisited customer, 1 = the least (steps
  /// with one unvisited customer left are not counted).
  double chosen_rank_fraction = std::numeric_limits<double>::quiet_NaN();
  double feasible = std::numeric_limits<double>::quiet_NaN();  ///< mean S over the unvisited feasible customers
  double hidden = std::numeric_limits<double>::quiet_NaN();    ///< over the unvisited infeasible ones (what PRE hides)
  int64_t steps = 0;                                           ///< decoding steps that chose a customer
  double cost = 0.0;
};

/// The statistics of every instance of `instances` (decoded together in one batch).
std::vector<SimilarityStats> similarity_statistics(model::RoutingModelImpl& model, const Instance& instances,
                                                   const SimilarityOptions& options);

}  // namespace nco::train
