// Bounds-checked little/big-endian reading of an in-memory byte buffer. Every reader of a binary
// format goes through this, so a truncated or corrupt file is a DataError naming the file and
// the byte offset, never an out-of-bounds read.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace nco::io {

class ByteReader {
 public:
  /// `context` names the source in errors (usually the file name).
  ByteReader(std::string_view data, std::string context) : data_(data), context_(std::move(context)) {}

  std::size_t offset() const { return pos_; }
  std::size_t size() const { return data_.size(); }
  std::size_t remaining() const { return data_.size() - pos_; }
  bool at_end() const { return pos_ == data_.size(); }
  void seek(std::size_t offset);

  uint8_t u8();
  uint16_t le16();
  uint32_t le32();
  uint64_t le64();
  int64_t le_signed(std::size_t nbytes);  ///< two's complement, 1..8 bytes
  double be_f64();
  std::string_view bytes(std::size_t n);
  /// Reads up to and excluding '\n' (which is consumed).
  std::string_view line();

  [[noreturn]] void fail(const std::string& message) const;
  const std::string& context() const { return context_; }

 private:
  void need(std::size_t n) const;

  std::string_view data_;
  std::string context_;
  std::size_t pos_ = 0;
};

/// Little-endian appends, for writers.
void put_le16(std::string& out, uint16_t v);
void put_le32(std::string& out, uint32_t v);
void put_le64(std::string& out, uint64_t v);
void put_be_f64(std::string& out, double v);

}  // namespace nco::io
