#include "analysis/heatmap.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/error.h"
#include "io/canvas.h"

namespace nco::train {

namespace {

constexpr int64_t kMargin = 24, kGap = 36, kTitleScale = 2, kLabelScale = 1, kBarWidth = 18;
constexpr Rgb kMasked{255, 255, 255}, kFrame{90, 90, 90}, kInk{20, 20, 20};

std::string three_decimals(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

void frame(Canvas& c, int64_t x, int64_t y, int64_t w, int64_t h) {
  c.fill(x - 1, y - 1, w + 2, 1, kFrame);
  c.fill(x - 1, y + h, w + 2, 1, kFrame);
  c.fill(x - 1, y - 1, 1, h + 2, kFrame);
  c.fill(x + w, y - 1, 1, h + 2, kFrame);
}

}  // namespace

RgbImage similarity_heatmap(const std::vector<HeatmapPanel>& panels, const std::string& caption) {
  if (panels.empty()) throw Error("similarity_heatmap: no panel");
  int64_t n = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& p : panels) {
    if (!p.matrix) throw Error("similarity_heatmap: panel '" + p.title + "' has no matrix");
    n = std::max(n, p.matrix->n());
    for (double v : p.matrix->values) {
      if (std::isnan(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  if (!(lo <= hi)) lo = 0, hi = 1;  // nothing shown
  const double span = hi > lo ? hi - lo : 1.0;
  // Cells of a few pixels: about 420 pixels a panel whatever N is.
  const int64_t cell = std::clamp<int64_t>(420 / std::max<int64_t>(n, 1), 1, 16);
  const int64_t side = cell * n;
  const int64_t title_h = Canvas::text_height(kTitleScale) + 10;
  const int64_t axis_h = Canvas::text_height(kLabelScale) + 8;
  const int64_t bar_labels = Canvas::text_width("0.000", kLabelScale) + 8;
  int64_t width = kMargin;
  for (std::size_t i = 0; i < panels.size(); ++i) {
    width += std::max(side, Canvas::text_width(panels[i].title, kTitleScale)) + kGap;
  }
  width += kBarWidth + bar_labels + kMargin;
  const int64_t caption_h = Canvas::text_height(kLabelScale) + 12;
  width = std::max(width, Canvas::text_width(caption, kLabelScale) + 2 * kMargin);
  const int64_t height = kMargin + title_h + side + axis_h + caption_h + kMargin;

  Canvas c(width, height);
  const int64_t top = kMargin + title_h;
  int64_t x = kMargin;
  for (const auto& p : panels) {
    const SimilarityMatrix& m = *p.matrix;
    c.text(x, kMargin, p.title, kTitleScale, kInk);
    for (int64_t r = 0; r < m.n(); ++r) {
      for (int64_t col = 0; col < m.n(); ++col) {
        const double v = m.at(r, col);
        c.fill(x + col * cell, top + r * cell, cell, cell, std::isnan(v) ? kMasked : dark_high_colour((v - lo) / span));
      }
    }
    frame(c, x, top, m.n() * cell, m.n() * cell);
    c.text(x, top + side + 4, "1", kLabelScale, kInk);
    const std::string last = std::to_string(m.n());
    c.text(x + m.n() * cell - Canvas::text_width(last, kLabelScale), top + side + 4, last, kLabelScale, kInk);
    x += std::max(side, Canvas::text_width(p.title, kTitleScale)) + kGap;
  }
  // The colour bar: top = the largest value shown.
  for (int64_t y = 0; y < side; ++y) {
    const double t = side > 1 ? 1.0 - static_cast<double>(y) / static_cast<double>(side - 1) : 1.0;
    c.fill(x, top + y, kBarWidth, 1, dark_high_colour(t));
  }
  frame(c, x, top, kBarWidth, side);
  c.text(x + kBarWidth + 6, top, three_decimals(hi), kLabelScale, kInk);
  c.text(x + kBarWidth + 6, top + side - Canvas::text_height(kLabelScale), three_decimals(lo), kLabelScale, kInk);
  c.text(kMargin, top + side + axis_h + 4, caption, kLabelScale, kInk);
  return c.image();
}

}  // namespace nco::train
