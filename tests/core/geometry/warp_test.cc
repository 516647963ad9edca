#include "core/geometry/warp.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/geometry/se3.h"

namespace regnet {
namespace {

PinholeCamera Camera(double skew = 0.0) {
  PinholeCamera c;
  c.fx = 80.0;
  c.fy = 75.0;
  c.cx = 40.5;
  c.cy = 29.0;
  c.skew = skew;
  return c;
}

Rigid3d Motion() {
  Vector6d d;
  d << 0.1, -0.05, 0.2, 0.03, -0.08, 0.05;
  return SE3Exp(d);
}

TEST(Warp, IdentityReturnsThePixel) {
  const PinholeCamera cam = Camera(0.7);
  const WarpPoint w = WarpPixel({12.5, 30.5}, 2.0, Rigid3d(), cam, cam);
  ASSERT_TRUE(w.valid);
  EXPECT_NEAR(w.uv.x(), 12.5, 1e-12);
  EXPECT_NEAR(w.uv.y(), 30.5, 1e-12);
  EXPECT_NEAR(w.point_in_cam1.z(), 2.0, 1e-12);
}

TEST(Warp, MatchesProjectOfTransformedPoint) {
  const PinholeCamera cam0 = Camera(), cam1 = Camera(0.3).Scaled(1.2, 0.9);
  const Rigid3d t = Motion();
  const Eigen::Vector2d x0(33.5, 17.5);
  const WarpPoint w = WarpPixel(x0, 3.0, t, cam0, cam1);
  ASSERT_TRUE(w.valid);
  const Eigen::Vector2d ref = cam1.Project(t * cam0.Unproject(x0, 3.0));
  EXPECT_LT((w.uv - ref).norm(), 1e-12);
}

TEST(Warp, DerivativesMatchFiniteDifferences) {
  for (double skew : {0.0, 1.5}) {
    const PinholeCamera cam0 = Camera(skew),
                        cam1 = Camera(skew).Scaled(0.8, 1.1);
    const Rigid3d t = Motion();
    const Eigen::Vector2d x0(51.5, 9.5);
    const double depth = 2.5;
    const WarpPoint w = WarpPixel(x0, depth, t, cam0, cam1);
    ASSERT_TRUE(w.valid);
    const double eps = 1e-6;
    for (int i = 0; i < 6; ++i) {
      Vector6d e = Vector6d::Zero();
      e(i) = eps;
      const Eigen::Vector2d fd =
          (WarpPixel(x0, depth, PerturbLeft(e, t), cam0, cam1).uv -
           WarpPixel(x0, depth, PerturbLeft(-e, t), cam0, cam1).uv) /
          (2 * eps);
      EXPECT_LT((fd - w.duv_ddelta.col(i)).norm(), 1e-5)
          << "skew " << skew << " col " << i;
    }
    const Eigen::Vector2d fd_d =
        (WarpPixel(x0, depth + eps, t, cam0, cam1).uv -
         WarpPixel(x0, depth - eps, t, cam0, cam1).uv) /
        (2 * eps);
    EXPECT_LT((fd_d - w.duv_ddepth).norm(), 1e-6);
  }
}

TEST(Warp, InvalidDepthAndBehindCamera) {
  const PinholeCamera cam = Camera();
  EXPECT_FALSE(WarpPixel({10.5, 10.5}, 0.0, Rigid3d(), cam, cam).valid);
  EXPECT_FALSE(
      WarpPixel({10.5, 10.5}, std::nan(""), Rigid3d(), cam, cam).valid);
  Rigid3d back;
  back.translation = Eigen::Vector3d(0, 0, -5);
  const WarpPoint w = WarpPixel({10.5, 10.5}, 2.0, back, cam, cam);
  EXPECT_FALSE(w.valid);
  EXPECT_TRUE(w.uv.allFinite());
  EXPECT_EQ(w.duv_ddelta.norm(), 0.0);
}

TEST(Sampling, PixelCentresAndMidpoints) {
  ImageF img(4, 3, 2);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) {
      img.at(x, y, 0) = static_cast<float>(10 * y + x);
      img.at(x, y, 1) = static_cast<float>(-x);
    }
  float v[2];
  ASSERT_TRUE(SampleBilinear(img, 1.5, 2.5, v));  // centre of pixel (1, 2)
  EXPECT_FLOAT_EQ(v[0], 21.0f);
  EXPECT_FLOAT_EQ(v[1], -1.0f);
  ASSERT_TRUE(
      SampleBilinear(img, 2.0, 1.0, v));  // between (1,0),(2,0),(1,1),(2,1)
  EXPECT_FLOAT_EQ(v[0], 6.5f);
  EXPECT_FLOAT_EQ(v[1], -1.5f);
}

TEST(Sampling, ValidOnlyWithAllFourTapsInside) {
  ImageF img(4, 3, 1, 1.0f);
  float v;
  EXPECT_TRUE(SampleBilinear(img, 0.5, 0.5, &v));
  EXPECT_FALSE(SampleBilinear(img, 0.49, 1.0, &v));
  EXPECT_EQ(v, 0.0f);
  EXPECT_TRUE(SampleBilinear(img, 3.49, 2.49, &v));
  EXPECT_TRUE(SampleBilinear(img, 3.5, 2.5, &v));  // the last pixel centre
  EXPECT_FLOAT_EQ(v, 1.0f);
  EXPECT_FALSE(
      SampleBilinear(img, 3.51, 1.0, &v));  // column 4 would get weight
  EXPECT_FALSE(SampleBilinear(img, 1.0, 2.51, &v));
  EXPECT_TRUE(BilinearInside(0.5, 0.5, 4, 3));
  EXPECT_FALSE(BilinearInside(3.6, 0.5, 4, 3));
}

TEST(Sampling, GradientMatchesFiniteDifferences) {
  ImageF img(5, 5, 1);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 5; ++x)
      img.at(x, y) = static_cast<float>(std::sin(x + 0.3 * y * y));
  double value;
  Eigen::Vector2d g;
  ASSERT_TRUE(SampleBilinearWithGradient(img, 2.3, 1.8, 0, &value, &g));
  const double eps = 1e-5;
  double a, b;
  Eigen::Vector2d dummy;
  SampleBilinearWithGradient(img, 2.3 + eps, 1.8, 0, &a, &dummy);
  SampleBilinearWithGradient(img, 2.3 - eps, 1.8, 0, &b, &dummy);
  EXPECT_NEAR((a - b) / (2 * eps), g.x(), 1e-6);
  SampleBilinearWithGradient(img, 2.3, 1.8 + eps, 0, &a, &dummy);
  SampleBilinearWithGradient(img, 2.3, 1.8 - eps, 0, &b, &dummy);
  EXPECT_NEAR((a - b) / (2 * eps), g.y(), 1e-6);
  float f;
  SampleBilinear(img, 2.3, 1.8, &f);
  EXPECT_NEAR(f, value, 1e-6);
}

}  // namespace
}  // namespace regnet
