// SHA-256 (FIPS 180-4), for the weights digest a training run reports.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace nco {

class Sha256 {
 public:
  Sha256();
  void update(std::string_view data);
  void update(const void* data, std::size_t size);
  /// The digest as 64 lowercase hex characters. The object is spent afterwards.
  std::string hex();

 private:
  void block(const uint8_t* p);
  std::array<uint32_t, 8> h_;
  uint8_t buffer_[64];
  std::size_t buffered_ = 0;
  uint64_t length_ = 0;
};

}  // namespace nco
