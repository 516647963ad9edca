// The DeMoN dev pairs in ../shared/data/demon: every pair decodes, and warping
// v1 into v0 with the ground-truth depth and pose explains the images much
// better than no warp (a check of the camera, pose and depth conventions
// together).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "loaders/io/dataset.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

float Grey(const ImageRgb8& im, int x, int y) {
  return (im.at(x, y, 0) + im.at(x, y, 1) + im.at(x, y, 2)) / 3.f;
}

// Bilinear grey value at pixel position (px, py) (pixel centres at integers);
// false outside the image.
bool SampleGrey(const ImageRgb8& im, double px, double py, float* out) {
  if (px < 0 || py < 0 || px > im.width() - 1 || py > im.height() - 1)
    return false;
  const int x0 = std::min(static_cast<int>(px), im.width() - 2);
  const int y0 = std::min(static_cast<int>(py), im.height() - 2);
  const double ax = px - x0, ay = py - y0;
  *out = static_cast<float>(
      (1 - ay) * ((1 - ax) * Grey(im, x0, y0) + ax * Grey(im, x0 + 1, y0)) +
      ay * ((1 - ax) * Grey(im, x0, y0 + 1) + ax * Grey(im, x0 + 1, y0 + 1)));
  return true;
}

struct WarpErrors {
  double warped = 0;    // mean |I0 - I1(warp(x))|
  double identity = 0;  // mean |I0 - I1(x)| over the same pixels
  int pixels = 0;
};

// Warps v1 into v0: pixel x of v0 with depth z goes to X0 = z K0^-1 (x+0.5),
// X1 = cam1_from_cam0 X0, and is compared with v1 sampled at pi(K1 X1) - 0.5.
WarpErrors WarpV1IntoV0(const ImagePair& pair) {
  const Rigid3d cam1_from_cam0 = pair.cam1_from_cam0();
  WarpErrors e;
  const Frame& f0 = pair.v0;
  for (int y = 0; y < f0.image.height(); ++y) {
    for (int x = 0; x < f0.image.width(); ++x) {
      const float z = f0.depth.at(x, y);
      if (!(z > 0)) continue;
      const Eigen::Vector3d x0 =
          f0.camera.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5), z);
      const Eigen::Vector3d x1 = cam1_from_cam0 * x0;
      if (x1.z() <= 1e-6) continue;
      const Eigen::Vector2d uv = pair.v1.camera.Project(x1);
      float warped;
      if (!SampleGrey(pair.v1.image, uv.x() - 0.5, uv.y() - 0.5, &warped))
        continue;
      const float i0 = Grey(f0.image, x, y);
      e.warped += std::abs(i0 - warped);
      e.identity += std::abs(i0 - Grey(pair.v1.image, x, y));
      ++e.pixels;
    }
  }
  if (e.pixels > 0) {
    e.warped /= e.pixels;
    e.identity /= e.pixels;
  }
  return e;
}

class DemonRealData
    : public ::testing::TestWithParam<std::pair<const char*, int>> {};

TEST_P(DemonRealData, DecodesAndWarpsWithGroundTruth) {
  const std::string file = std::string("data/demon/") + GetParam().first;
  REGNET_REQUIRE_SHARED(path, file);
  auto dataset = OpenDataset(path);
  ASSERT_EQ(static_cast<int>(dataset->NumPairs()), GetParam().second);
  std::vector<double> ratios;
  for (size_t i = 0; i < dataset->NumPairs(); ++i) {
    const ImagePair pair = dataset->ReadPair(i);
    SCOPED_TRACE(pair.name);
    for (const Frame* f : {&pair.v0, &pair.v1}) {
      EXPECT_EQ(f->image.width(), 640);
      EXPECT_EQ(f->image.height(), 480);
      EXPECT_EQ(f->depth.width(), 640);
      EXPECT_EQ(f->depth.height(), 480);
      const Eigen::Matrix3d r = f->cam_from_world.rotation;
      // The TUM-derived rotations are orthonormal to ~5e-4 only.
      EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 2e-3);
      EXPECT_GT(r.determinant(), 0.99);
    }
    const WarpErrors e = WarpV1IntoV0(pair);
    ASSERT_GT(e.pixels, 1000) << "too few valid, visible pixels";
    ratios.push_back(e.warped / std::max(e.identity, 1e-9));
  }
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2,
                   ratios.end());
  const double median = ratios[ratios.size() / 2];
  std::printf("%s: median warped / unwarped photometric error %.3f\n",
              GetParam().first, median);
  EXPECT_LT(median, 0.6);
}

INSTANTIATE_TEST_SUITE_P(DevFiles, DemonRealData,
                         ::testing::Values(std::make_pair("sun3d_dev.h5", 20),
                                           std::make_pair("rgbd_dev.h5", 20),
                                           std::make_pair("mvs_dev.h5", 17),
                                           std::make_pair("scenes11_dev.h5",
                                                          32)));

}  // namespace
}  // namespace regnet
