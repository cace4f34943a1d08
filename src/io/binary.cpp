#include "io/binary.h"

#include <cstring>

#include "core/error.h"

namespace nco::io {

void ByteReader::fail(const std::string& message) const {
  throw DataError(context_ + ": offset " + std::to_string(pos_) + ": " + message);
}

void ByteReader::need(std::size_t n) const {
  if (n > remaining()) {
    fail("truncated: needs " + std::to_string(n) + " more bytes, " + std::to_string(remaining()) + " left");
  }
}

void ByteReader::seek(std::size_t offset) {
  if (offset > data_.size()) fail("seek past the end (to " + std::to_string(offset) + ")");
  pos_ = offset;
}

uint8_t ByteReader::u8() {
  need(1);
  return static_cast<uint8_t>(data_[pos_++]);
}

uint16_t ByteReader::le16() {
  need(2);
  const auto* p = reinterpret_cast<const unsigned char*>(data_.data() + pos_);
  pos_ += 2;
  return static_cast<uint16_t>(p[0] | (p[1] << 8));
}

uint32_t ByteReader::le32() {
  need(4);
  const auto* p = reinterpret_cast<const unsigned char*>(data_.data() + pos_);
  pos_ += 4;
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}

uint64_t ByteReader::le64() {
  const uint64_t lo = le32();
  const uint64_t hi = le32();
  return lo | (hi << 32);
}

int64_t ByteReader::le_signed(std::size_t nbytes) {
  if (nbytes == 0) return 0;
  if (nbytes > 8) fail("integer of " + std::to_string(nbytes) + " bytes does not fit in 64 bits");
  need(nbytes);
  uint64_t v = 0;
  for (std::size_t i = 0; i < nbytes; ++i) v |= static_cast<uint64_t>(static_cast<unsigned char>(data_[pos_ + i])) << (8 * i);
  pos_ += nbytes;
  if (nbytes < 8 && (v >> (8 * nbytes - 1)) & 1) v |= ~uint64_t{0} << (8 * nbytes);  // sign-extend
  return static_cast<int64_t>(v);
}

double ByteReader::be_f64() {
  need(8);
  uint64_t bits = 0;
  for (int i = 0; i < 8; ++i) bits = (bits << 8) | static_cast<unsigned char>(data_[pos_ + i]);
  pos_ += 8;
  double v;
  std::memcpy(&v, &bits, 8);
  return v;
}

std::string_view ByteReader::bytes(std::size_t n) {
  need(n);
  const auto out = data_.substr(pos_, n);
  pos_ += n;
  return out;
}

std::string_view ByteReader::line() {
  const auto nl = data_.find('\n', pos_);
  if (nl == std::string_view::npos) fail("truncated: unterminated text line");
  const auto out = data_.substr(pos_, nl - pos_);
  pos_ = nl + 1;
  return out;
}

void put_le16(std::string& out, uint16_t v) {
  out += static_cast<char>(v & 0xff);
  out += static_cast<char>(v >> 8);
}

void put_le32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xff);
}

void put_le64(std::string& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out += static_cast<char>((v >> (8 * i)) & 0xff);
}

void put_be_f64(std::string& out, double v) {
  uint64_t bits;
  std::memcpy(&bits, &v, 8);
  for (int i = 7; i >= 0; --i) out += static_cast<char>((bits >> (8 * i)) & 0xff);
}

}  // namespace nco::io
