#include "core/geometry/camera.h"

#include <gtest/gtest.h>

namespace regnet {
namespace {

PinholeCamera TestCamera() {
  PinholeCamera c;
  c.fx = 500;
  c.fy = 480;
  c.cx = 320;
  c.cy = 240;
  c.skew = 1.5;
  return c;
}

TEST(PinholeCamera, ProjectInvertsUnproject) {
  const PinholeCamera c = TestCamera();
  const Eigen::Vector2d uv(123.25, 400.5);
  const Eigen::Vector3d p = c.Unproject(uv, 2.5);
  EXPECT_NEAR(p.z(), 2.5, 1e-12);
  EXPECT_NEAR((c.Project(p) - uv).norm(), 0.0, 1e-9);
}

TEST(PinholeCamera, KMatchesProject) {
  const PinholeCamera c = TestCamera();
  const Eigen::Vector3d p(0.3, -0.2, 1.7);
  const Eigen::Vector3d h = c.K() * p;
  EXPECT_NEAR((h.head<2>() / h.z() - c.Project(p)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((c.KInverse() * c.K() - Eigen::Matrix3d::Identity()).norm(), 0.0,
              1e-12);
}

TEST(PinholeCamera, ScaledKeepsImageCornersAligned) {
  // Halving the image: the image corner (0, 0) stays at (0, 0) and the point
  // seen at continuous coordinate u is seen at 0.5 * u.
  const PinholeCamera c = TestCamera();
  const PinholeCamera h = c.Scaled(0.5, 0.5);
  const Eigen::Vector3d p(0.1, 0.2, 3.0);
  const Eigen::Vector2d uv = c.Project(p);
  const Eigen::Vector2d uv_half = h.Project(p);
  EXPECT_NEAR(uv_half.x(), 0.5 * uv.x(), 1e-9);
  EXPECT_NEAR(uv_half.y(), 0.5 * uv.y(), 1e-9);
}

}  // namespace
}  // namespace regnet
