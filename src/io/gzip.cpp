#include "io/gzip.h"

#include <zlib.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace nco {

namespace {

// deflateInit2/inflateInit2 take windowBits + 16 for a gzip wrapper instead of zlib's.
constexpr int kGzipWindowBits = 15 + 16;

}  // namespace

bool is_gzip(std::string_view bytes) {
  return bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0x1f && static_cast<unsigned char>(bytes[1]) == 0x8b;
}

std::string gzip_compress(std::string_view text) {
  z_stream zs{};
  if (deflateInit2(&zs, Z_BEST_COMPRESSION, Z_DEFLATED, kGzipWindowBits, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    throw Error("gzip: zlib's deflate could not be initialised");
  }
  // Without a header of our own zlib writes mtime 0 and OS 3 (Unix); set it explicitly so the
  // bytes do not depend on the zlib build.
  gz_header header{};
  header.os = 255;  // unknown
  deflateSetHeader(&zs, &header);
  std::string out(deflateBound(&zs, static_cast<uLong>(text.size())) + 32, '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
  zs.avail_in = static_cast<uInt>(text.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&zs, Z_FINISH);
  const auto written = zs.total_out;
  deflateEnd(&zs);
  if (rc != Z_STREAM_END) throw Error("gzip: deflate did not finish (zlib code " + std::to_string(rc) + ")");
  out.resize(written);
  return out;
}

std::string gzip_decompress(std::string_view bytes, const std::string& origin) {
  if (!is_gzip(bytes)) throw DataError(origin + ": not a gzip file");
  std::string out;
  z_stream zs{};
  if (inflateInit2(&zs, kGzipWindowBits) != Z_OK) throw Error(origin + ": zlib's inflate could not be initialised");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  zs.avail_in = static_cast<uInt>(bytes.size());
  char buffer[1 << 16];
  for (;;) {
    zs.next_out = reinterpret_cast<Bytef*>(buffer);
    zs.avail_out = sizeof buffer;
    const int rc = inflate(&zs, Z_NO_FLUSH);
    out.append(buffer, sizeof buffer - zs.avail_out);
    if (rc == Z_STREAM_END) {
      if (zs.avail_in == 0) break;
      // Another member follows (as `cat a.gz b.gz` makes): decode it too.
      if (inflateReset(&zs) != Z_OK) break;
      continue;
    }
    if (rc != Z_OK) {
      inflateEnd(&zs);
      throw DataError(origin + ": damaged gzip data (" + (zs.msg ? std::string(zs.msg) : "zlib code " + std::to_string(rc)) + ")");
    }
    if (zs.avail_in == 0 && zs.avail_out != 0) {
      inflateEnd(&zs);
      throw DataError(origin + ": truncated gzip data");
    }
  }
  inflateEnd(&zs);
  return out;
}

std::string read_maybe_gzip_file(const std::string& path) {
  std::string bytes = read_file(path);
  return is_gzip(bytes) ? gzip_decompress(bytes, path) : bytes;
}

void write_gzip_file_atomic(const std::string& path, std::string_view text) { write_file_atomic(path, gzip_compress(text)); }

}  // namespace nco
