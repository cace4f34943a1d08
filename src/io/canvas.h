// A small raster canvas for the figures nco writes itself (no plotting library is a dependency):
// filled rectangles, text in a 5x7 bitmap font (digits, letters shown in capitals, common
// punctuation) and a perceptual colour ramp.
#pragma once

#include <cstdint>
#include <string>

#include "io/png.h"

namespace nco {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

/// The viridis ramp reversed: t = 0 pale yellow, t = 1 dark violet, so that darker means more
/// (the convention of the paper's similarity heatmaps). t is clamped to [0, 1].
Rgb dark_high_colour(double t);

class Canvas {
 public:
  Canvas(int64_t width, int64_t height, Rgb background = {255, 255, 255});

  /// Fills [x, x + w) x [y, y + h), clipped to the canvas.
  void fill(int64_t x, int64_t y, int64_t w, int64_t h, Rgb colour);
  /// Draws `text` with its top-left corner at (x, y); each font pixel is scale x scale.
  void text(int64_t x, int64_t y, const std::string& text, int64_t scale, Rgb colour = {0, 0, 0});
  static int64_t text_width(const std::string& text, int64_t scale);
  static int64_t text_height(int64_t scale);

  const RgbImage& image() const { return image_; }

 private:
  RgbImage image_;
};

}  // namespace nco
