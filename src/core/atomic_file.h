// Whole-file reads and crash-safe writes. A reader never sees a half-written file: writes go to
// a temporary file in the target's directory, are flushed to disk, then renamed over the target.
#pragma once

#include <string>
#include <string_view>

namespace nco {

/// The whole file as bytes. Throws DataError naming the file if it cannot be read.
std::string read_file(const std::string& path);

/// Replaces `path` with `contents` atomically (temp + fsync + rename). Throws Error naming the path.
void write_file_atomic(const std::string& path, std::string_view contents);

/// True if `path` names an existing regular file.
bool file_exists(const std::string& path);

}  // namespace nco
