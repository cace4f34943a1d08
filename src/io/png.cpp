#include "io/png.h"

#include <zlib.h>

#include <cstring>

#include "core/atomic_file.h"
#include "core/error.h"

namespace nco {

namespace {

constexpr char kSignature[] = "\x89PNG\r\n\x1a\n";
constexpr std::size_t kSignatureSize = 8;

void put_u32(std::string& out, uint32_t v) {
  out.push_back(static_cast<char>((v >> 24) & 0xff));
  out.push_back(static_cast<char>((v >> 16) & 0xff));
  out.push_back(static_cast<char>((v >> 8) & 0xff));
  out.push_back(static_cast<char>(v & 0xff));
}

uint32_t get_u32(const std::string& in, std::size_t pos) {
  const auto b = [&](std::size_t k) { return static_cast<uint32_t>(static_cast<unsigned char>(in[pos + k])); };
  return (b(0) << 24) | (b(1) << 16) | (b(2) << 8) | b(3);
}

uint32_t chunk_crc(const std::string& type, const std::string& data) {
  uLong crc = ::crc32(0L, Z_NULL, 0);
  crc = ::crc32(crc, reinterpret_cast<const Bytef*>(type.data()), static_cast<uInt>(type.size()));
  crc = ::crc32(crc, reinterpret_cast<const Bytef*>(data.data()), static_cast<uInt>(data.size()));
  return static_cast<uint32_t>(crc);
}

void put_chunk(std::string& out, const std::string& type, const std::string& data) {
  put_u32(out, static_cast<uint32_t>(data.size()));
  out += type;
  out += data;
  put_u32(out, chunk_crc(type, data));
}

}  // namespace

RgbImage::RgbImage(int64_t w, int64_t h, uint8_t r, uint8_t g, uint8_t b) : width(w), height(h) {
  pixels.resize(static_cast<std::size_t>(w * h * 3));
  for (std::size_t i = 0; i < pixels.size(); i += 3) {
    pixels[i] = r;
    pixels[i + 1] = g;
    pixels[i + 2] = b;
  }
}

std::string encode_png(const RgbImage& image) {
  if (image.width <= 0 || image.height <= 0) throw Error("encode_png: empty image");
  if (image.pixels.size() != static_cast<std::size_t>(image.width * image.height * 3)) {
    throw Error("encode_png: the pixel buffer does not hold width x height RGB pixels");
  }
  // Each row is preceded by its filter byte (0: none); zlib's deflate does the rest.
  const std::size_t row_bytes = static_cast<std::size_t>(image.width * 3);
  std::string raw;
  raw.reserve((row_bytes + 1) * static_cast<std::size_t>(image.height));
  for (int64_t y = 0; y < image.height; ++y) {
    raw.push_back('\0');
    raw.append(reinterpret_cast<const char*>(image.pixels.data()) + y * row_bytes, row_bytes);
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(packed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), Z_BEST_COMPRESSION) != Z_OK) {
    throw Error("encode_png: zlib compression failed");
  }
  packed.resize(packed_size);

  std::string header;
  put_u32(header, static_cast<uint32_t>(image.width));
  put_u32(header, static_cast<uint32_t>(image.height));
  header += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bits, RGB, deflate, filter set 0, no interlace
  std::string out(kSignature, kSignatureSize);
  put_chunk(out, "IHDR", header);
  put_chunk(out, "IDAT", packed);
  put_chunk(out, "IEND", "");
  return out;
}

void write_png(const std::string& path, const RgbImage& image) { write_file_atomic(path, encode_png(image)); }

RgbImage decode_png(const std::string& bytes, const std::string& origin) {
  const auto fail = [&](const std::string& why) { return DataError(origin + ": " + why); };
  if (bytes.size() < kSignatureSize || std::memcmp(bytes.data(), kSignature, kSignatureSize) != 0) {
    throw fail("not a PNG file (bad signature)");
  }
  RgbImage image;
  std::string packed;
  bool ended = false;
  for (std::size_t pos = kSignatureSize; pos < bytes.size() && !ended;) {
    if (pos + 12 > bytes.size()) throw fail("truncated chunk at byte " + std::to_string(pos));
    const uint32_t length = get_u32(bytes, pos);
    if (length > bytes.size() - pos - 12) throw fail("truncated chunk at byte " + std::to_string(pos));
    const std::string type = bytes.substr(pos + 4, 4);
    const std::string data = bytes.substr(pos + 8, length);
    if (get_u32(bytes, pos + 8 + length) != chunk_crc(type, data)) throw fail("CRC mismatch in chunk " + type);
    if (type == "IHDR") {
      if (length != 13) throw fail("IHDR of " + std::to_string(length) + " bytes");
      image.width = get_u32(data, 0);
      image.height = get_u32(data, 4);
      if (data.substr(8, 5) != std::string("\x08\x02\x00\x00\x00", 5)) throw fail("not an 8-bit RGB non-interlaced PNG");
      if (image.width <= 0 || image.height <= 0 || image.width * image.height > (int64_t{1} << 28)) {
        throw fail("image size " + std::to_string(image.width) + "x" + std::to_string(image.height) + " out of range");
      }
    } else if (type == "IDAT") {
      packed += data;
    } else if (type == "IEND") {
      ended = true;
    }
    pos += 12 + length;
  }
  if (image.width == 0) throw fail("no IHDR chunk");
  if (!ended) throw fail("no IEND chunk");
  const std::size_t row_bytes = static_cast<std::size_t>(image.width * 3);
  uLongf raw_size = static_cast<uLongf>((row_bytes + 1) * static_cast<std::size_t>(image.height));
  std::string raw(raw_size, '\0');
  if (uncompress(reinterpret_cast<Bytef*>(raw.data()), &raw_size, reinterpret_cast<const Bytef*>(packed.data()),
                 static_cast<uLong>(packed.size())) != Z_OK ||
      raw_size != raw.size()) {
    throw fail("image data does not inflate to " + std::to_string(image.height) + " rows");
  }
  image.pixels.resize(row_bytes * static_cast<std::size_t>(image.height));
  for (int64_t y = 0; y < image.height; ++y) {
    const std::size_t at = static_cast<std::size_t>(y) * (row_bytes + 1);
    if (raw[at] != '\0') throw fail("row " + std::to_string(y) + " uses a PNG filter this reader does not decode");
    std::memcpy(image.pixels.data() + y * row_bytes, raw.data() + at + 1, row_bytes);
  }
  return image;
}

}  // namespace nco
