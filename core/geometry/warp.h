#pragma once

#include <Eigen/Core>

#include "core/geometry/camera.h"
#include "core/geometry/image.h"
#include "core/geometry/rigid3.h"

namespace regnet {

// The warp tau(x, T, D) of the paper (Sec. 3.1) on the host: a pixel x of v0
// with camera-z depth D is lifted with cam0, moved by T = cam1_from_cam0 and
// projected with cam1. Coordinates are continuous (core/camera.h): the centre
// of pixel (col, row) is at (col + 0.5, row + 0.5).
struct WarpPoint {
  // Warped continuous coordinates (u, v) in v1.
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  // The point in cam1's frame, T * X.
  Eigen::Vector3d point_in_cam1 = Eigen::Vector3d::Zero();
  // depth > 0 and point_in_cam1.z() > min_z. When false, uv and the derivatives
  // are zero (never NaN).
  bool valid = false;
  // d(u, v)/d delta for the left perturbation T <- exp(delta) * T, delta =
  // (rho, phi) (paper Eq. 5, the analytic factor).
  Eigen::Matrix<double, 2, 6> duv_ddelta = Eigen::Matrix<double, 2, 6>::Zero();
  // d(u, v)/dD (paper Eq. 6).
  Eigen::Vector2d duv_ddepth = Eigen::Vector2d::Zero();
};

// Warps continuous v0 coordinates x0 (e.g. (col + 0.5, row + 0.5)) with depth
// D.
WarpPoint WarpPixel(const Eigen::Vector2d& x0, double depth,
                    const Rigid3d& cam1_from_cam0, const PinholeCamera& cam0,
                    const PinholeCamera& cam1, double min_z = 1e-6);

// True when bilinear sampling at continuous (u, v) has all taps of non-zero
// weight inside a width x height image: 0.5 <= u <= width - 0.5 and the same
// for v (between the outermost pixel centres). The torch sampler
// (core/torch_geometry.h) uses the same rule.
bool BilinearInside(double u, double v, int width, int height);

// Bilinear sampling of all channels of `image` at continuous (u, v) (reads
// pixel position (u - 0.5, v - 0.5)). Returns false, and zeros, outside
// BilinearInside. `values` must hold image.channels() entries.
bool SampleBilinear(const ImageF& image, double u, double v, float* values);

// Bilinear sample and its derivative with respect to (u, v) of channel c; false
// (and zeros) outside as above.
bool SampleBilinearWithGradient(const ImageF& image, double u, double v, int c,
                                double* value, Eigen::Vector2d* gradient);

}  // namespace regnet
