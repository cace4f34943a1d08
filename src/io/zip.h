// A zip archive reader (stored and deflated entries, zip64 sizes and offsets, CRC-checked) and a
// writer of stored entries. Enough for numpy's .npz (np.savez / np.savez_compressed) and for
// PyTorch's zip checkpoints.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace nco::io {

struct ZipEntry {
  std::string name;
  uint16_t method = 0;           ///< 0 stored, 8 deflate
  uint32_t crc32 = 0;
  uint64_t compressed_size = 0;
  uint64_t uncompressed_size = 0;
  uint64_t local_header_offset = 0;
};

class ZipReader {
 public:
  /// Parses the central directory of `archive` (which must outlive the reader). Throws DataError
  /// naming `context` on anything malformed.
  ZipReader(std::string_view archive, std::string context);

  const std::vector<ZipEntry>& entries() const { return entries_; }
  /// Entry by exact name, or nullptr.
  const ZipEntry* find(std::string_view name) const;
  /// The uncompressed contents of an entry, CRC-checked.
  std::string read(const ZipEntry& entry) const;

  const std::string& context() const { return context_; }

 private:
  std::string_view archive_;
  std::string context_;
  std::vector<ZipEntry> entries_;
};

class ZipWriter {
 public:
  /// Adds a stored (uncompressed) entry. Entries and the archive must each stay below 4 GiB.
  void add(const std::string& name, std::string_view data);
  /// The complete archive bytes.
  std::string finish();

 private:
  std::string out_;
  std::string central_;
  uint16_t count_ = 0;
};

}  // namespace nco::io
