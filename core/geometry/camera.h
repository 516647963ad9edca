#pragma once

#include <Eigen/Core>

namespace regnet {

// A pinhole camera with DeMoN's parametrisation: fx fy skew cx cy in pixels of
// the stored image:
//   u = fx * X / Z + skew * Y / Z + cx,   v = fy * Y / Z + cy,
// in continuous image coordinates where the centre of pixel (x, y) is at
// (x + 0.5, y + 0.5) and the image spans [0, W] x [0, H] (DeMoN, COLMAP).
// Sampling an image at (u, v) therefore reads pixel position (u - 0.5, v -
// 0.5).
struct PinholeCamera {
  double fx = 1.0;
  double fy = 1.0;
  double cx = 0.0;
  double cy = 0.0;
  double skew = 0.0;

  Eigen::Matrix3d K() const;
  Eigen::Matrix3d KInverse() const;

  // Projects a point in the camera frame to pixel coordinates (no validity
  // check).
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_cam) const;
  // The point at camera-z depth `depth` seen at pixel (u, v).
  Eigen::Vector3d Unproject(const Eigen::Vector2d& uv, double depth) const;

  // The camera of the same view resampled to an image scaled by (sx, sy), e.g.
  // for an image pyramid or a resize from W x H to W' x H' with sx = W'/W, sy =
  // H'/H. With corner-aligned continuous coordinates this is u' = sx * u.
  PinholeCamera Scaled(double sx, double sy) const;

  bool operator==(const PinholeCamera& other) const;
};

}  // namespace regnet
