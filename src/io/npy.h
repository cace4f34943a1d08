// numpy .npy arrays and .npz archives (np.savez / np.savez_compressed), read and written.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "io/zip.h"

namespace nco::io {

enum class DType { Bool, Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Float32, Float64 };

std::size_t dtype_size(DType t);
/// numpy descr string of a dtype, e.g. "<f4", "|b1".
std::string dtype_descr(DType t);

struct NpyArray {
  DType dtype = DType::Float32;
  std::vector<int64_t> shape;  ///< empty for a 0-d array
  std::string data;            ///< C-order, little-endian

  int64_t numel() const;
  /// Elements converted to double / int64 (bools to 0/1). Integers wider than 53 bits lose
  /// precision in as_doubles.
  std::vector<double> as_doubles() const;
  std::vector<int64_t> as_ints() const;

  static NpyArray from_floats(const std::vector<float>& values, std::vector<int64_t> shape);
  static NpyArray from_ints(const std::vector<int64_t>& values, std::vector<int64_t> shape);
  static NpyArray from_bools(const std::vector<uint8_t>& values, std::vector<int64_t> shape);
};

/// Parses a .npy file image. Throws DataError naming `context`.
NpyArray parse_npy(std::string_view bytes, const std::string& context);
/// A .npy file image (format version 1.0, header padded to 64 bytes as numpy does).
std::string write_npy(const NpyArray& array);

/// An .npz archive; arrays are parsed on demand, so an archive may hold dtypes we never read.
class NpzFile {
 public:
  /// Reads `path` (or, with from_bytes, an in-memory image named `context`).
  static NpzFile open(const std::string& path);
  static NpzFile from_bytes(std::string bytes, std::string context);

  /// Array names without the ".npy" suffix, in archive order.
  std::vector<std::string> names() const;
  bool has(const std::string& name) const;
  /// Throws DataError naming the file and the key if absent or malformed.
  NpyArray get(const std::string& name) const;
  const std::string& context() const { return context_; }

 private:
  std::shared_ptr<const std::string> bytes_;
  std::shared_ptr<const ZipReader> zip_;
  std::string context_;
};

/// An .npz image (stored entries, like np.savez) of the named arrays.
std::string write_npz(const std::vector<std::pair<std::string, NpyArray>>& arrays);

}  // namespace nco::io
