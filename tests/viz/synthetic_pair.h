#pragma once

#include <Eigen/Geometry>
#include <cmath>

#include "core/geometry/image_pair.h"

namespace regnet {
namespace test {

// A smooth texture on the world plane z = plane_z, seen by two cameras: v0 at
// the world origin, v1 at cam1_from_cam0. Images and depths are computed
// exactly per pixel (ray-plane intersection), so the ground-truth warp explains
// I2 up to bilinear interpolation. The colours keep the texture in the grey
// levels.
inline double PlaneTexture(double x, double y) {
  return 0.5 + 0.22 * std::sin(3.1 * x + 0.7) * std::cos(2.6 * y - 0.3) +
         0.18 * std::sin(6.3 * x - 4.1 * y + 0.2) +
         0.08 * std::cos(11.0 * y + 2.0 * x);
}

inline Frame RenderPlaneView(const Rigid3d& cam_from_world, int width,
                             int height, const PinholeCamera& camera,
                             double plane_z) {
  Frame f;
  f.camera = camera;
  f.cam_from_world = cam_from_world;
  f.image = ImageRgb8(width, height, 3);
  f.depth = ImageF(width, height, 1);
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  const Eigen::Vector3d centre = world_from_cam.translation;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const Eigen::Vector3d ray_cam = camera.Unproject({x + 0.5, y + 0.5}, 1.0);
      const Eigen::Vector3d ray = world_from_cam.rotation * ray_cam;
      const double t = (plane_z - centre.z()) / ray.z();
      const Eigen::Vector3d p = centre + t * ray;
      const double g =
          std::fmin(std::fmax(PlaneTexture(p.x(), p.y()), 0.0), 1.0);
      f.image.at(x, y, 0) = static_cast<uint8_t>(std::lround(255 * g));
      f.image.at(x, y, 1) =
          static_cast<uint8_t>(std::lround(255 * (0.1 + 0.8 * g)));
      f.image.at(x, y, 2) = static_cast<uint8_t>(std::lround(255 * (1.0 - g)));
      f.depth.at(x, y) = static_cast<float>((cam_from_world * p).z());
    }
  }
  return f;
}

// An 80x60 pair of the plane at depth 2 with a small rotation and translation.
inline ImagePair SyntheticPlanePair(int width = 80, int height = 60) {
  PinholeCamera camera;
  camera.fx = camera.fy = 0.9 * width;
  camera.cx = width / 2.0;
  camera.cy = height / 2.0;
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(2.0 * M_PI / 180.0,
                        Eigen::Vector3d(0.2, 1.0, 0.1).normalized())
          .toRotationMatrix();
  const Rigid3d cam1_from_cam0(r, Eigen::Vector3d(0.08, -0.03, 0.05));
  ImagePair pair;
  pair.name = "synthetic/plane";
  pair.v0 = RenderPlaneView(Rigid3d::Identity(), width, height, camera, 2.0);
  pair.v1 = RenderPlaneView(cam1_from_cam0, width, height, camera, 2.0);
  return pair;
}

}  // namespace test
}  // namespace regnet
