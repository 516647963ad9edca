#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/geometry/image.h"
#include "viz/display.h"
#include "viz/png.h"

// Rendering tests skip without an X display (scripts/test.sh starts an Xvfb).
#define REGNET_REQUIRE_DISPLAY() \
  if (!::regnet::HasDisplay()) GTEST_SKIP() << "no X display (DISPLAY unset)"

namespace regnet {
namespace test {

// Mean over a rectangle of an RGB8 image of (r + g + b) / 3.
inline double MeanBrightness(const ImageRgb8& image, int x, int y, int w,
                             int h) {
  double sum = 0.0;
  for (int yy = y; yy < y + h; ++yy) {
    for (int xx = x; xx < x + w; ++xx) {
      sum += (image.at(xx, yy, 0) + image.at(xx, yy, 1) + image.at(xx, yy, 2)) /
             3.0;
    }
  }
  return sum / (static_cast<double>(w) * h);
}

// Number of distinct colours in an image (a blank render has one or two).
inline size_t CountColors(const ImageRgb8& image) {
  std::vector<uint32_t> colors;
  colors.reserve(image.width() * image.height());
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      colors.push_back((image.at(x, y, 0) << 16) | (image.at(x, y, 1) << 8) |
                       image.at(x, y, 2));
    }
  }
  std::sort(colors.begin(), colors.end());
  return std::unique(colors.begin(), colors.end()) - colors.begin();
}

// Writes a rendered image to $REGNET_VIZ_KEEP/<name>.png when that variable is
// set, so a person can look at what the tests rendered.
inline void KeepForInspection(const ImageRgb8& image, const std::string& name) {
  const char* dir = std::getenv("REGNET_VIZ_KEEP");
  if (dir != nullptr && dir[0] != '\0')
    WritePng(image, std::string(dir) + "/" + name + ".png");
}

}  // namespace test
}  // namespace regnet
