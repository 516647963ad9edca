#include "viz/color_map.h"

#include <algorithm>
#include <cmath>

#include "core/util/check.h"

namespace regnet {
namespace {

// Control points at t = i / (n - 1).
const std::vector<Rgb8>& ControlPoints(ColorMap map) {
  static const std::vector<Rgb8> kGrayPoints = {{0, 0, 0}, {255, 255, 255}};
  static const std::vector<Rgb8> kViridisPoints = {
      {68, 1, 84},    {72, 40, 120},  {62, 73, 137},  {49, 104, 142},
      {38, 130, 142}, {31, 158, 137}, {53, 183, 121}, {109, 205, 89},
      {180, 222, 44}, {253, 231, 37}};
  static const std::vector<Rgb8> kTurboPoints = {
      {48, 18, 59},   {67, 85, 195},  {70, 134, 251}, {41, 187, 236},
      {24, 222, 193}, {70, 247, 131}, {140, 255, 73}, {194, 238, 52},
      {237, 208, 58}, {254, 160, 49}, {240, 97, 23},  {203, 42, 4},
      {122, 4, 3}};
  static const std::vector<Rgb8> kInfernoPoints = {
      {0, 0, 4},      {31, 12, 72},   {85, 15, 109},
      {136, 34, 106}, {186, 54, 85},  {227, 89, 51},
      {249, 140, 10}, {249, 201, 50}, {252, 255, 164}};
  // Cividis (Nunez, Anderton, Renslow 2018): viridis made uniform for
  // red-green colour-vision deficiency as well.
  static const std::vector<Rgb8> kCividisPoints = {{0, 34, 78},
                                                   {53, 69, 108},
                                                   {124, 123, 120},
                                                   {188, 175, 111},
                                                   {254, 232, 56}};
  switch (map) {
    case ColorMap::kCividis:
      return kCividisPoints;
    case ColorMap::kGray:
      return kGrayPoints;
    case ColorMap::kViridis:
      return kViridisPoints;
    case ColorMap::kTurbo:
      return kTurboPoints;
    case ColorMap::kInferno:
      return kInfernoPoints;
  }
  return kGrayPoints;
}

}  // namespace

ColorMap ParseColorMap(const std::string& name) {
  if (name == "gray" || name == "grey") return ColorMap::kGray;
  if (name == "viridis") return ColorMap::kViridis;
  if (name == "turbo") return ColorMap::kTurbo;
  if (name == "inferno") return ColorMap::kInferno;
  if (name == "cividis") return ColorMap::kCividis;
  REGNET_THROW() << "unknown colour map '" << name
                 << "' (expected gray, viridis, cividis, turbo or inferno)";
}

const char* ColorMapName(ColorMap map) {
  switch (map) {
    case ColorMap::kGray:
      return "gray";
    case ColorMap::kViridis:
      return "viridis";
    case ColorMap::kTurbo:
      return "turbo";
    case ColorMap::kInferno:
      return "inferno";
    case ColorMap::kCividis:
      return "cividis";
  }
  return "?";
}

Rgb8 MapColor(ColorMap map, double t) {
  if (!(t > 0.0)) t = 0.0;  // also catches NaN
  if (t > 1.0) t = 1.0;
  const auto& points = ControlPoints(map);
  const double s = t * (points.size() - 1);
  const size_t i = std::min(static_cast<size_t>(s), points.size() - 2);
  const double f = s - i;
  Rgb8 out;
  for (int c = 0; c < 3; ++c) {
    const double v = (1.0 - f) * points[i][c] + f * points[i + 1][c];
    out[c] = static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
  }
  return out;
}

std::vector<Rgb8> SampleColorMap(ColorMap map, int n) {
  REGNET_CHECK(n >= 2) << "a colour map needs at least 2 samples, got " << n;
  std::vector<Rgb8> out(n);
  for (int i = 0; i < n; ++i)
    out[i] = MapColor(map, static_cast<double>(i) / (n - 1));
  return out;
}

ImageRgb8 ApplyColorMap(const ImageF& values, double lo, double hi,
                        ColorMap map, Rgb8 invalid) {
  REGNET_CHECK(values.channels() == 1)
      << "ApplyColorMap expects a single-channel image, got "
      << values.channels() << " channels";
  REGNET_CHECK(hi > lo) << "colour range must have hi > lo, got [" << lo << ", "
                        << hi << "]";
  ImageRgb8 out(values.width(), values.height(), 3);
  const double scale = 1.0 / (hi - lo);
  for (int y = 0; y < values.height(); ++y) {
    for (int x = 0; x < values.width(); ++x) {
      const float v = values.at(x, y);
      const Rgb8 c =
          std::isfinite(v) ? MapColor(map, (v - lo) * scale) : invalid;
      for (int k = 0; k < 3; ++k) out.at(x, y, k) = c[k];
    }
  }
  return out;
}

}  // namespace regnet
