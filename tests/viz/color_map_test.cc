#include "viz/color_map.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/util/check.h"

namespace regnet {
namespace {

int Luma(const Rgb8& c) {
  return (299 * c[0] + 587 * c[1] + 114 * c[2]) / 1000;
}

TEST(ColorMapTest, EndpointsAndClamping) {
  EXPECT_EQ(MapColor(ColorMap::kGray, 0.0), (Rgb8{0, 0, 0}));
  EXPECT_EQ(MapColor(ColorMap::kGray, 1.0), (Rgb8{255, 255, 255}));
  EXPECT_EQ(MapColor(ColorMap::kGray, 0.5), (Rgb8{128, 128, 128}));
  EXPECT_EQ(MapColor(ColorMap::kViridis, -3.0),
            MapColor(ColorMap::kViridis, 0.0));
  EXPECT_EQ(MapColor(ColorMap::kViridis, 7.0),
            MapColor(ColorMap::kViridis, 1.0));
  EXPECT_EQ(MapColor(ColorMap::kTurbo, std::nan("")),
            MapColor(ColorMap::kTurbo, 0.0));
}

TEST(ColorMapTest, ViridisAndInfernoBrightenMonotonically) {
  for (ColorMap map :
       {ColorMap::kViridis, ColorMap::kInferno, ColorMap::kGray}) {
    const auto samples = SampleColorMap(map, 64);
    for (size_t i = 1; i < samples.size(); ++i) {
      EXPECT_GE(Luma(samples[i]), Luma(samples[i - 1]))
          << ColorMapName(map) << " at " << i;
    }
    EXPECT_LT(Luma(samples.front()), 60) << ColorMapName(map);
    EXPECT_GT(Luma(samples.back()), 200) << ColorMapName(map);
  }
}

TEST(ColorMapTest, ParseNamesRoundTrip) {
  for (ColorMap map : {ColorMap::kGray, ColorMap::kViridis, ColorMap::kTurbo,
                       ColorMap::kInferno}) {
    EXPECT_EQ(ParseColorMap(ColorMapName(map)), map);
  }
  EXPECT_THROW(ParseColorMap("jet"), Error);
}

TEST(ColorMapTest, ApplyColorMapUsesRangeAndInvalidColour) {
  ImageF values(3, 1, 1);
  values.at(0, 0) = 2.0f;
  values.at(1, 0) = 4.0f;
  values.at(2, 0) = std::nanf("");
  const ImageRgb8 rgb =
      ApplyColorMap(values, 2.0, 4.0, ColorMap::kGray, {1, 2, 3});
  EXPECT_EQ(rgb.at(0, 0, 0), 0);
  EXPECT_EQ(rgb.at(1, 0, 1), 255);
  EXPECT_EQ(rgb.at(2, 0, 0), 1);
  EXPECT_EQ(rgb.at(2, 0, 2), 3);
  EXPECT_THROW(ApplyColorMap(values, 1.0, 1.0, ColorMap::kGray), Error);
}

}  // namespace
}  // namespace regnet
