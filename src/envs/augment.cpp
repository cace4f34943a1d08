#include <torch/types.h>

#include "envs/instance.h"

namespace nco {

Instance augment8(const Instance& instance) {
  Instance out = instance.repeat_blocks(8);
  const auto x = instance.locs.select(2, 0).unsqueeze(2);
  const auto y = instance.locs.select(2, 1).unsqueeze(2);
  const auto fx = 1 - x, fy = 1 - y;
  out.locs = torch::cat({torch::cat({x, y}, 2), torch::cat({fx, y}, 2), torch::cat({x, fy}, 2), torch::cat({fx, fy}, 2),
                         torch::cat({y, x}, 2), torch::cat({fy, x}, 2), torch::cat({y, fx}, 2), torch::cat({fy, fx}, 2)},
                        0);
  return out;
}

}  // namespace nco
