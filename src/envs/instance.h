// A batch of VRP instances as tensors: what generators produce, the environment steps over and
// the models embed. Node 0 is the depot. Attributes a variant lacks hold neutral values (see
// instance_set.h), and the per-instance flags say which constraints apply, so one batch may mix
// variants.
#pragma once

#include <string>
#include <vector>

#include <ATen/core/Tensor.h>

#include "problem/instance_set.h"

namespace nco {

struct Instance {
  Protocol protocol = Protocol::Mvmoe;
  at::Tensor locs;         ///< [B, N+1, 2] f32
  at::Tensor linehaul;     ///< [B, N+1] f32 deliveries divided by the capacity (depot 0)
  at::Tensor backhaul;     ///< [B, N+1] f32 pickups divided by the capacity (mvmoe: the negated negative demands)
  at::Tensor tw_start;     ///< [B, N+1] f32 (depot row: depot window; no TW: 0)
  at::Tensor tw_end;       ///< [B, N+1] f32 (no TW: +inf)
  at::Tensor service;      ///< [B, N+1] f32 (depot and no TW: 0)
  at::Tensor route_limit;  ///< [B] f32 (no L: +inf)
  at::Tensor capacity;     ///< [B] f32 the unit the demands were divided by (40 for MVMoE N=50; 1 for RL4CO files)
  at::Tensor open;         ///< [B] bool
  at::Tensor has_backhaul; ///< [B] bool
  at::Tensor mixed;        ///< [B] bool (RouteFinder MB)
  at::Tensor has_limit;    ///< [B] bool
  at::Tensor has_tw;       ///< [B] bool
  std::string source;      ///< where the batch came from, for error messages

  int64_t batch() const;
  int64_t size() const;    ///< N, customers per instance
  std::vector<Variant> variants() const;

  /// Demands divided by the capacity in float32, exactly as the official loaders do.
  static Instance from_set(const InstanceSet& set);

  enum class DemandUnits { Normalised, Capacity };
  /// Back to host arrays. Normalised: demands as fractions of capacity 1 (the RL4CO layout).
  /// Capacity: integer demands in units of `capacity` (the MVMoE .pkl layout); throws Error if
  /// the demands are not integers in those units.
  InstanceSet to_set(DemandUnits units) const;

  /// Rows [begin, end).
  Instance slice(int64_t begin, int64_t end) const;
  /// The whole batch repeated `times` times, block by block (row k*B + b is a copy of row b).
  Instance repeat_blocks(int64_t times) const;
};

/// The 8 dihedral transforms of the unit square, applied to the coordinates and stacked block
/// by block: rows k*B .. (k+1)*B-1 hold transform k = (x,y), (1-x,y), (x,1-y), (1-x,1-y), (y,x),
/// (1-y,x), (y,1-x), (1-y,1-x). Transform 0 is the identity. Everything else is repeated.
Instance augment8(const Instance& instance);

}  // namespace nco
