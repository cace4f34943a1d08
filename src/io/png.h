// PNG encoding of RGB images (8 bits per channel, no interlace): what the analysis figures are
// saved as. zlib does the compression; the format's chunks and CRCs are written here.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace nco {

/// A raster image, rows top to bottom, 3 bytes (R, G, B) per pixel.
struct RgbImage {
  int64_t width = 0, height = 0;
  std::vector<uint8_t> pixels;  ///< width * height * 3

  RgbImage() = default;
  /// A width x height image filled with one colour.
  RgbImage(int64_t width, int64_t height, uint8_t r = 255, uint8_t g = 255, uint8_t b = 255);
};

/// The PNG file's bytes. Throws Error if the image is empty or its pixel buffer has the wrong size.
std::string encode_png(const RgbImage& image);

/// encode_png, written atomically (temp + rename).
void write_png(const std::string& path, const RgbImage& image);

/// Decodes a PNG this encoder wrote (8-bit RGB, filter 0 per row), for tests and round trips.
/// Throws DataError naming `origin` on anything else or on a damaged file (bad signature, CRC).
RgbImage decode_png(const std::string& bytes, const std::string& origin);

}  // namespace nco
