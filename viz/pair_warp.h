#pragma once

#include "core/geometry/image.h"
#include "core/geometry/image_pair.h"
#include "core/geometry/rigid3.h"

namespace regnet {

// v1's image (the paper's I2) resampled into v0's frame: every pixel x of v0
// reads I2 at tau(x, T, D) (core/warp.h), so where pose and depth are right the
// result equals I1. This is the "I2 warped into I1" panel of the qualitative
// figure.
struct WarpedTarget {
  // RGB8 at v0's size; pixels that do not warp inside v1 are black.
  ImageRgb8 image;
  // |grey(I1) - grey(warped I2)| with grey levels in [0, 1] (so the error is in
  // [0, 1]); NaN where the pixel is not valid.
  ImageF error;
  // Pixels with depth > 0, in front of v1 and sampled inside v1.
  int num_valid = 0;
  // Mean of `error` over the valid pixels (NaN when none).
  double mean_error = 0.0;
};

// Warps v1 into v0 with cam1_from_cam0 and depth0 (v0's size; empty = v0's
// stored depth). Throws regnet::Error when there is no usable depth or sizes
// disagree.
WarpedTarget WarpTargetIntoSource(const ImagePair& pair,
                                  const Rigid3d& cam1_from_cam0,
                                  const ImageF& depth0 = ImageF());

}  // namespace regnet
