#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/image.h"

namespace regnet {

// Scalar -> RGB colour maps for error maps, depth, cost heat maps and point
// clouds. The control points are written here (sampled from the published
// perceptual maps); colours between them are interpolated linearly in RGB.
enum class ColorMap {
  kGray,     // black -> white
  kViridis,  // dark purple -> blue -> green -> yellow (perceptually ordered)
  kTurbo,    // dark blue -> cyan -> green -> yellow -> red (rainbow-like)
  kInferno,  // black -> purple -> orange -> pale yellow (errors: dark = small)
  kCividis,  // dark blue -> grey -> yellow (uniform also for red-green CVD)
};
// Viridis, cividis, inferno and gray are safe for colour-blind readers and
// print in greyscale in order; turbo is neither (kept for the familiar
// rainbow look on request).

using Rgb8 = std::array<uint8_t, 3>;

// "gray", "viridis", "cividis", "turbo", "inferno"; throws regnet::Error for
// other names.
ColorMap ParseColorMap(const std::string& name);
const char* ColorMapName(ColorMap map);

// The colour of t in [0, 1] (clamped; NaN gives the colour of 0).
Rgb8 MapColor(ColorMap map, double t);

// `n` evenly spaced colours from t = 0 to t = 1 (n >= 2), e.g. for a lookup
// table.
std::vector<Rgb8> SampleColorMap(ColorMap map, int n);

// Maps a single-channel float image to RGB: value v -> MapColor((v - lo) / (hi
// - lo)). Non-finite values are drawn in `invalid` (0 is an ordinary value
// here: callers that use 0 = invalid, like depth, pass NaN for those pixels).
// Requires hi > lo.
ImageRgb8 ApplyColorMap(const ImageF& values, double lo, double hi,
                        ColorMap map, Rgb8 invalid = {128, 128, 128});

}  // namespace regnet
