#pragma once

// A synthetic textured plane seen by two pinhole cameras, for the engine tests.

#include <cmath>
#include <random>

#include "core/geometry/image_pair.h"
#include "core/geometry/se3.h"

namespace regnet {
namespace test {

// Smooth multi-frequency texture in [0.1, 0.9] on plane coordinates (metres).
inline double PlaneTexture(double a, double b) {
  return 0.5 + 0.18 * std::sin(4.0 * a + 1.0) * std::cos(3.0 * b) +
         0.12 * std::sin(9.0 * a - 7.0 * b) +
         0.08 * std::cos(13.0 * b + 5.0 * a);
}

inline PinholeCamera PlaneCamera(int width, int height) {
  PinholeCamera c;
  c.fx = 0.85 * width;
  c.fy = 0.85 * width;
  c.cx = 0.5 * width;
  c.cy = 0.5 * height;
  return c;
}

// Renders the plane n^T X = dist (in cam0's frame) into a camera with
// cam_from_cam0; fills the grey texture (as RGB8) and the camera-z depth.
inline Frame RenderPlane(const Rigid3d& cam_from_cam0, int width, int height) {
  const Eigen::Vector3d n0 = Eigen::Vector3d(0.15, -0.1, 1.0).normalized();
  const double dist0 = 2.0;
  const Eigen::Vector3d e1 = n0.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d e2 = n0.cross(e1);
  // The plane in this camera: (R n0)^T X = dist0 + (R n0)^T t.
  const Eigen::Vector3d n = cam_from_cam0.rotation * n0;
  const double dist = dist0 + n.dot(cam_from_cam0.translation);
  Frame f;
  f.camera = PlaneCamera(width, height);
  f.cam_from_world = cam_from_cam0;  // world = cam0
  f.image = ImageRgb8(width, height, 3);
  f.depth = ImageF(width, height, 1);
  const Rigid3d cam0_from_cam = cam_from_cam0.Inverse();
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const Eigen::Vector3d ray = f.camera.Unproject({x + 0.5, y + 0.5}, 1.0);
      const double z = dist / n.dot(ray);
      const Eigen::Vector3d x0 = cam0_from_cam * (z * ray);
      const double g = PlaneTexture(x0.dot(e1), x0.dot(e2));
      const uint8_t v = static_cast<uint8_t>(std::lround(255.0 * g));
      for (int c = 0; c < 3; ++c) f.image.at(x, y, c) = v;
      f.depth.at(x, y) = static_cast<float>(z);
    }
  }
  return f;
}

// The ground-truth motion of PlanePair.
inline Rigid3d PlaneMotion() {
  Vector6d d;
  d << 0.12, -0.04, 0.05, 0.02, -0.05, 0.03;
  return SE3Exp(d);
}

inline ImagePair PlanePair(int width, int height) {
  ImagePair p;
  p.name = "plane";
  p.v0 = RenderPlane(Rigid3d(), width, height);
  p.v1 = RenderPlane(PlaneMotion(), width, height);
  return p;
}

// The angle between two poses' rotations in degrees, through the SO(3) log:
// exact for the tiny angles the solver-agreement tests compare (PROTOCOL's
// acos((trace - 1) / 2), core/metrics.h, loses ~0.01 deg there).
inline double RotationErrorDeg(const Rigid3d& a, const Rigid3d& b) {
  return RotationAngle(a.rotation.transpose() * b.rotation) * 180.0 / M_PI;
}

// A left perturbation delta = (rho, phi): translation of norm `trans` in a
// random direction, each rotation component uniform in +-rot_deg.
inline Vector6d RandomPerturbation(std::mt19937* rng, double rot_deg,
                                   double trans) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vector6d d;
  const Eigen::Vector3d t(u(*rng), u(*rng), u(*rng));
  d.head<3>() = trans * t.normalized();
  for (int i = 3; i < 6; ++i) d(i) = rot_deg * M_PI / 180.0 * u(*rng);
  return d;
}

}  // namespace test
}  // namespace regnet
