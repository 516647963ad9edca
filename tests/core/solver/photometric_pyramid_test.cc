#include "core/solver/photometric_pyramid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/core/engine_test_util.h"

namespace regnet {
namespace {

TEST(PhotometricPyramid, LevelsHalveImagesAndCameras) {
  const ImagePair pair = test::PlanePair(100, 70);
  const std::vector<PhotometricLevel> levels =
      BuildPhotometricPyramid(pair, 4, 0, 0);
  ASSERT_EQ(levels.size(), 4u);
  // Coarsest first; odd sizes drop the last row / column.
  EXPECT_EQ(levels[3].image0.width(), 100);
  EXPECT_EQ(levels[2].image0.width(), 50);
  EXPECT_EQ(levels[1].image0.height(), 17);
  EXPECT_EQ(levels[0].image0.width(), 12);
  EXPECT_EQ(levels[0].image0.height(), 8);
  EXPECT_EQ(levels[0].depth0.width(), 12);
  EXPECT_EQ(levels[0].image1.width(), 12);
  EXPECT_DOUBLE_EQ(levels[0].camera0.fx, pair.v0.camera.fx / 8);
  EXPECT_DOUBLE_EQ(levels[0].camera1.cx, pair.v1.camera.cx / 8);
  // Grey levels in [0, 1]; the coarse value is the 2x2 mean.
  const ImageF& fine = levels[3].image0;
  const ImageF& half = levels[2].image0;
  EXPECT_NEAR(
      half.at(3, 4),
      0.25 * (fine.at(6, 8) + fine.at(7, 8) + fine.at(6, 9) + fine.at(7, 9)),
      1e-6);
  EXPECT_NEAR(fine.at(5, 5), pair.v0.image.at(5, 5) / 255.0, 1e-6);
  // Stops before a side gets below 8 pixels.
  EXPECT_EQ(BuildPhotometricPyramid(pair, 8, 0, 0).size(), 4u);
}

TEST(PhotometricPyramid, DepthAveragesValidTapsAndIsSanitised) {
  ImagePair pair = test::PlanePair(32, 24);
  pair.v0.depth.at(0, 0) = 0.0f;
  pair.v0.depth.at(1, 0) = std::numeric_limits<float>::quiet_NaN();
  pair.v0.depth.at(0, 1) = std::numeric_limits<float>::infinity();
  const float d11 = pair.v0.depth.at(1, 1);
  pair.v0.depth.at(2, 0) = -1.0f;
  pair.v0.depth.at(3, 0) = 0.0f;
  pair.v0.depth.at(2, 1) = 0.0f;
  pair.v0.depth.at(3, 1) = 0.0f;
  const std::vector<PhotometricLevel> levels =
      BuildPhotometricPyramid(pair, 2, 0, 0);
  ASSERT_EQ(levels.size(), 2u);
  EXPECT_EQ(levels[1].depth0.at(1, 0), 0.0f);       // NaN -> invalid
  EXPECT_EQ(levels[1].depth0.at(0, 1), 0.0f);       // inf -> invalid
  EXPECT_EQ(levels[1].depth0.at(2, 0), 0.0f);       // negative -> invalid
  EXPECT_FLOAT_EQ(levels[0].depth0.at(0, 0), d11);  // the one valid tap
  EXPECT_EQ(levels[0].depth0.at(1, 0), 0.0f);       // none valid
}

TEST(PhotometricPyramid, ResizesAndChecksInput) {
  const ImagePair pair = test::PlanePair(64, 48);
  const std::vector<PhotometricLevel> levels =
      BuildPhotometricPyramid(pair, 1, 32, 24);
  ASSERT_EQ(levels.size(), 1u);
  EXPECT_EQ(levels[0].image0.width(), 32);
  EXPECT_EQ(levels[0].depth0.height(), 24);
  EXPECT_DOUBLE_EQ(levels[0].camera0.fx, pair.v0.camera.fx / 2);
  ImagePair no_depth = pair;
  no_depth.v0.depth = ImageF();
  EXPECT_THROW(BuildPhotometricPyramid(no_depth, 1, 0, 0), Error);
  EXPECT_THROW(BuildPhotometricPyramid(pair, 0, 0, 0), Error);
  EXPECT_THROW(BuildPhotometricPyramid(pair, 1, 32, 0), Error);
}

}  // namespace
}  // namespace regnet
