// The best complete tour seen so far for each row of a batch, over every rollout a search makes:
// what makes a search's answer never worse than any tour it has looked at.
#pragma once

#include <cstdint>

#include <ATen/core/Tensor.h>

namespace nco::search {

class BestTours {
 public:
  /// `rows` rows; tours are kept zero-padded to `length` actions.
  BestTours(int64_t rows, int64_t length);

  /// Offers finished trajectories: costs [B, P], actions [B, P, T] (T <= length), and optionally
  /// which of them count ([B, P] bool). A row's tour is replaced only by a strictly cheaper, different
  /// one (so a tour keeps the cost it was first offered with).
  void offer(const at::Tensor& cost, const at::Tensor& actions, const at::Tensor& counts = {});

  const at::Tensor& cost() const { return cost_; }        ///< [B] f32 (+inf before any offer)
  const at::Tensor& actions() const { return actions_; }  ///< [B, length] int64

 private:
  at::Tensor cost_, actions_;
};

}  // namespace nco::search
