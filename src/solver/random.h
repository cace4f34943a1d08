// The solver's random numbers: xoshiro256** (Blackman & Vigna) seeded through splitmix64, with
// our own arithmetic for uniform draws. The standard library's distributions may differ between
// versions, these do not, so a seed and an iteration budget give the same search everywhere; a
// draw costs a few instructions (the searches draw once per insertion position).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace nco::solver {

class Random {
 public:
  explicit Random(uint64_t seed) {
    for (auto& word : state_) {
      seed += 0x9E3779B97F4A7C15ull;
      uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      word = z ^ (z >> 31);
    }
  }
  uint64_t next() {
    const uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }
  /// In [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// In [0, bound).
  int below(int bound) { return std::min(bound - 1, static_cast<int>(uniform() * bound)); }
  /// Fisher-Yates with these draws.
  template <typename T>
  void shuffle(std::vector<T>& items) {
    for (int k = static_cast<int>(items.size()) - 1; k > 0; --k) std::swap(items[static_cast<std::size_t>(k)], items[static_cast<std::size_t>(below(k + 1))]);
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t state_[4];
};

}  // namespace nco::solver
