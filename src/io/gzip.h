// gzip files (RFC 1952) for results that are committed: per-instance tables compress 3-5x.
// The writer is deterministic (no file name, modification time 0, OS byte "unknown"), so the same
// text always gives the same bytes and a rerun that changes nothing changes no committed file.
#pragma once

#include <string>
#include <string_view>

namespace nco {

/// The gzip encoding of `text` (deflate at the best compression level).
std::string gzip_compress(std::string_view text);

/// The text inside a gzip file's bytes (concatenated members too); `origin` names the file in
/// the DataError a damaged or truncated stream gets.
std::string gzip_decompress(std::string_view bytes, const std::string& origin);

/// Whether `bytes` start with the gzip magic number.
bool is_gzip(std::string_view bytes);

/// The contents of `path`, decompressed if the file is gzip (whatever its name).
std::string read_maybe_gzip_file(const std::string& path);

/// Writes gzip_compress(text) to `path` atomically.
void write_gzip_file_atomic(const std::string& path, std::string_view text);

}  // namespace nco
