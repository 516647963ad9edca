#pragma once

#include <string>

#include "core/geometry/camera.h"
#include "core/geometry/image.h"
#include "core/geometry/rigid3.h"

namespace regnet {

// One view of a pair: the image, its depth and its camera.
struct Frame {
  // RGB8, 3 channels.
  ImageRgb8 image;
  // Camera-z depth in metres (synthetic units for Scenes11 and regnet synth),
  // same size as the image, 0 = invalid. Empty when the view has no depth at
  // all.
  ImageF depth;
  PinholeCamera camera;
  Rigid3d cam_from_world;
};

// Two views: v0 is the source ("I1" in the paper), v1 the target ("I2"). Pixels
// of v0 are warped into v1.
struct ImagePair {
  std::string name;
  Frame v0;
  Frame v1;

  // Ground truth relative motion (docs/PROTOCOL.md): R01 = R1 R0^T, t01 = t1 -
  // R01 t0.
  Rigid3d cam1_from_cam0() const {
    return v1.cam_from_world * v0.cam_from_world.Inverse();
  }
};

}  // namespace regnet
