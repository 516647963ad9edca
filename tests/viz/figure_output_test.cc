#include "viz/figure_output.h"

#include <gtest/gtest.h>

#include "core/util/check.h"

namespace regnet {
namespace {

TEST(FigureOutputTest, ParsesFormatListsAndRejectsUnknownNames) {
  EXPECT_EQ(ParseFigureFormats("png"),
            std::vector<FigureFormat>{FigureFormat::kPng});
  const std::vector<FigureFormat> all = {FigureFormat::kPdf, FigureFormat::kSvg,
                                         FigureFormat::kPng};
  EXPECT_EQ(ParseFigureFormats("pdf,svg,png,pdf"), all);
  EXPECT_THROW(ParseFigureFormats("png,eps"), Error);
  EXPECT_THROW(ParseFigureFormats(""), Error);
}

TEST(FigureOutputTest, ParsesSizesInCentimetresMillimetresAndInches) {
  FigureSize s = ParseFigureSize("17cm x 9cm");
  EXPECT_DOUBLE_EQ(s.width_cm, 17.0);
  EXPECT_DOUBLE_EQ(s.height_cm, 9.0);
  s = ParseFigureSize("6.5inx3in");
  EXPECT_DOUBLE_EQ(s.width_cm, 6.5 * 2.54);
  EXPECT_DOUBLE_EQ(s.height_cm, 3.0 * 2.54);
  s = ParseFigureSize("170mm");
  EXPECT_DOUBLE_EQ(s.width_cm, 17.0);
  EXPECT_DOUBLE_EQ(s.height_cm, 0.0);
  for (const char* bad : {"17", "17cm x", "x 9cm", "-3cm", "17pt", "cm"})
    EXPECT_THROW(ParseFigureSize(bad), Error) << bad;
}

TEST(FigureOutputTest, PathsTakeTheFormatsExtension) {
  EXPECT_EQ(FigurePath("out/basin.png", FigureFormat::kPdf), "out/basin.pdf");
  EXPECT_EQ(FigurePath("fig", FigureFormat::kSvg), "fig.svg");
}

TEST(FigureOutputTest, CanvasKeepsOwnPixelsWithoutSizeAndScalesWithDpi) {
  FigureOutputOptions o;
  FigureCanvas c = CanvasFor(o, 800, 600);
  EXPECT_EQ(c.width, 800);
  EXPECT_EQ(c.height, 600);
  EXPECT_DOUBLE_EQ(c.pixels_per_point, 1.0);
  o.dpi = 144.0;
  c = CanvasFor(o, 800, 600);
  EXPECT_EQ(c.width, 1600);
  EXPECT_DOUBLE_EQ(c.pixels_per_point, 2.0);
}

TEST(FigureOutputTest, CanvasOfAPhysicalSize) {
  FigureOutputOptions o;
  o.size = ParseFigureSize("2.54cm x 1.27cm");  // 1 x 0.5 in
  FigureCanvas c = CanvasFor(o, 800, 600);
  // 300 dpi by default with a size.
  EXPECT_EQ(c.width, 300);
  EXPECT_EQ(c.height, 150);
  EXPECT_NEAR(c.pixels_per_point, 300.0 / 72.0, 1e-12);
  o.dpi = 72.0;
  c = CanvasFor(o, 800, 600);
  EXPECT_EQ(c.width, 72);
  EXPECT_EQ(c.height, 36);
  // Width alone: the height follows the figure's aspect ratio.
  o.size.height_cm = 0.0;
  c = CanvasFor(o, 800, 600);
  EXPECT_EQ(c.height, 54);
}

TEST(FigureOutputTest, CheckRejectsBadDpiAndSizes) {
  FigureOutputOptions o;
  o.dpi = 10.0;
  EXPECT_THROW(o.Check(), Error);
  o.dpi = 0.0;
  o.size.height_cm = 5.0;  // a height without a width
  EXPECT_THROW(o.Check(), Error);
  o.formats.clear();
  EXPECT_THROW(o.Check(), Error);
}

}  // namespace
}  // namespace regnet
