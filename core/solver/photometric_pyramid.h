#pragma once

// The image pyramid of the conventional photometric problem on the host: grey
// levels of v0 and v1, v0's depth and both cameras at every level. Built once
// per pair and shared by the LibTorch solver (the reference) and the fused
// host solver (core/photometric_host_solver.h), so that both see the same
// data.

#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/image.h"
#include "core/geometry/image_pair.h"

namespace regnet {

// One pyramid level.
struct PhotometricLevel {
  // v0's grey levels in [0, 1] (the paper's I1), one channel.
  ImageF image0;
  // v1's grey levels in [0, 1] (I2), one channel; may differ in size from
  // image0.
  ImageF image1;
  // v0's camera-z depth at image0's size, 0 = invalid (never NaN, inf or < 0).
  ImageF depth0;
  // Intrinsics of image0 / image1 at this level's size.
  PinholeCamera camera0;
  PinholeCamera camera1;
};

// A depth map with NaN, inf and negative values set to 0 (invalid), resized to
// width x height with nearest-neighbour sampling (keeps depth edges and the
// 0 marker intact).
ImageF SanitizedDepth(const ImageF& depth, int width, int height);

// The next coarser level: 2x2 block means of the grey images (odd last
// rows / columns dropped), 2x2 means of the valid (> 0) depths (0 where none),
// cameras scaled by exactly 1/2 (the coarse pixel centre i + 0.5 sits at fine
// 2 i + 1 in continuous coordinates).
PhotometricLevel DownsamplePhotometricLevel(const PhotometricLevel& level);

// The pyramid of a pair, coarsest level first: level num_levels - 1 (or the
// last one built) is the pair at width x height (0 x 0 = the stored size);
// downsampling stops early when an image's side would get below 8 pixels.
// Throws regnet::Error when v0 has no depth, its depth and image sizes differ,
// or v1 has no image.
std::vector<PhotometricLevel> BuildPhotometricPyramid(const ImagePair& pair,
                                                      int num_levels, int width,
                                                      int height);

}  // namespace regnet
