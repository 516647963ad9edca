#include "core/geometry/image_ops.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/util/check.h"

namespace regnet {
namespace {

ImageRgb8 RandomRgb(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  ImageRgb8 image(width, height, 3);
  for (auto& v : image.vector()) v = static_cast<uint8_t>(rng() & 255);
  return image;
}

ImageRgb8 Solid(uint8_t r, uint8_t g, uint8_t b) {
  ImageRgb8 image(2, 1, 3);
  for (int x = 0; x < 2; ++x) {
    image.at(x, 0, 0) = r;
    image.at(x, 0, 1) = g;
    image.at(x, 0, 2) = b;
  }
  return image;
}

// BT.601 weights in 8 bits: the primaries give round(255 w) up to the
// fixed-point rounding (76.2 -> 76, 149.7 -> 150, 29.1 -> 29).
TEST(GreyImage8, PrimariesAndGreys) {
  EXPECT_EQ(GreyImage8(Solid(255, 0, 0)).at(0, 0), 76);
  EXPECT_EQ(GreyImage8(Solid(0, 255, 0)).at(0, 0), 150);
  EXPECT_EQ(GreyImage8(Solid(0, 0, 255)).at(0, 0), 29);
  for (int v : {0, 1, 77, 128, 254, 255}) {
    const auto u = static_cast<uint8_t>(v);
    EXPECT_EQ(GreyImage8(Solid(u, u, u)).at(1, 0), v) << v;
  }
}

// Every pixel is the real-valued luma rounded (within the fixed-point
// weights' error).
TEST(GreyImage8, RoundsTheLuma) {
  const ImageRgb8 rgb = RandomRgb(37, 23, 3);
  const ImageRgb8 grey = GreyImage8(rgb);
  ASSERT_EQ(grey.channels(), 1);
  ASSERT_EQ(grey.width(), 37);
  ASSERT_EQ(grey.height(), 23);
  for (int y = 0; y < 23; ++y) {
    for (int x = 0; x < 37; ++x) {
      const double luma =
          Rec601Luma(rgb.at(x, y, 0), rgb.at(x, y, 1), rgb.at(x, y, 2));
      EXPECT_LE(std::abs(grey.at(x, y) - luma), 0.53) << x << "," << y;
    }
  }
}

TEST(GreyImage8, CopiesAGreyImageAndRejectsOthers) {
  const ImageRgb8 one = ImageRgb8(3, 2, 1, 42);
  EXPECT_EQ(GreyImage8(one), one);
  EXPECT_THROW(GreyImage8(ImageRgb8()), Error);
  EXPECT_THROW(GreyImage8(ImageRgb8(3, 2, 2)), Error);
}

TEST(GreyImage, IsTheEightBitLevelsOver255) {
  const ImageRgb8 rgb = RandomRgb(16, 9, 4);
  const ImageRgb8 grey8 = GreyImage8(rgb);
  const ImageF grey = GreyImage(rgb);
  ASSERT_EQ(grey.width(), 16);
  ASSERT_EQ(grey.height(), 9);
  for (size_t i = 0; i < grey.size(); ++i) {
    EXPECT_NEAR(grey.data()[i], grey8.data()[i] / 255.0f, 1e-7f) << i;
  }
  EXPECT_EQ(GreyImage(Solid(255, 255, 255)).at(0, 0), 1.0f);
  EXPECT_EQ(GreyImage(Solid(0, 0, 0)).at(0, 0), 0.0f);
}

// Halving averages 2x2 blocks; doubling interpolates between pixel centres.
TEST(GreyImage, ResizesByAreaOrBilinear) {
  const ImageRgb8 rgb = RandomRgb(8, 6, 5);
  const ImageF full = GreyImage(rgb);
  const ImageF half = GreyImage(rgb, 4, 3);
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 4; ++x) {
      const float mean =
          0.25f * (full.at(2 * x, 2 * y) + full.at(2 * x + 1, 2 * y) +
                   full.at(2 * x, 2 * y + 1) + full.at(2 * x + 1, 2 * y + 1));
      EXPECT_NEAR(half.at(x, y), mean, 1e-6f) << x << "," << y;
    }
  }
  const ImageRgb8 row = RandomRgb(8, 1, 6);
  const ImageF row_grey = GreyImage(row);
  const ImageF twice = GreyImage(row, 16, 1);
  // Output pixel 2x + 1 lies a quarter of the way from input x to x + 1.
  for (int x = 0; x + 1 < 8; ++x) {
    EXPECT_NEAR(twice.at(2 * x + 1, 0),
                0.75f * row_grey.at(x, 0) + 0.25f * row_grey.at(x + 1, 0),
                1e-5f)
        << x;
  }
  EXPECT_THROW(GreyImage(rgb, 0, 3), Error);
}

TEST(Rec601Luma, WeightsSumToOne) {
  EXPECT_NEAR(Rec601Luma(255.0, 255.0, 255.0), 255.0, 1e-12);
  EXPECT_DOUBLE_EQ(Rec601Luma(1.0, 0.0, 0.0), 0.299);
  EXPECT_DOUBLE_EQ(Rec601Luma(0.0, 1.0, 0.0), 0.587);
  EXPECT_DOUBLE_EQ(Rec601Luma(0.0, 0.0, 1.0), 0.114);
}

}  // namespace
}  // namespace regnet
