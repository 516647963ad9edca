#pragma once

// Grey levels of colour images, the one conversion every part of the suite
// uses (the photometric pyramid, the classical methods, the figures): ITU-R
// BT.601 luma Y = 0.299 R + 0.587 G + 0.114 B, rounded to 8 bits exactly as
// cv::cvtColor's RGB2GRAY computes it.

#include "core/geometry/image.h"

namespace regnet {

// One-channel 8-bit grey levels of an RGB8 image (a one-channel image is
// copied).
ImageRgb8 GreyImage8(const ImageRgb8& image);

// Grey levels in [0, 1]: GreyImage8 / 255.
ImageF GreyImage(const ImageRgb8& image);

// GreyImage resized to width x height: area averaging when the width shrinks,
// bilinear interpolation otherwise (OpenCV's INTER_AREA / INTER_LINEAR on the
// [0, 1] levels).
ImageF GreyImage(const ImageRgb8& image, int width, int height);

// BT.601 luma of a colour with real-valued channels (a bilinear sample, say),
// in the units of the channels; not rounded.
inline double Rec601Luma(double r, double g, double b) {
  return 0.299 * r + 0.587 * g + 0.114 * b;
}

}  // namespace regnet
