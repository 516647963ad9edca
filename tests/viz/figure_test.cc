#include "viz/figure.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/util/check.h"
#include "core/util/file_util.h"
#include "tests/test_util.h"
#include "tests/viz/viz_test_util.h"
#include "viz/png.h"

namespace regnet {
namespace {

namespace fs = std::filesystem;

ImageRgb8 Checkerboard(int w, int h) {
  ImageRgb8 image(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const bool on = ((x / 8) + (y / 8)) % 2 == 0;
      image.at(x, y, 0) = on ? 230 : 20;
      image.at(x, y, 1) = on ? 40 : 200;
      image.at(x, y, 2) = 90;
    }
  }
  return image;
}

TEST(FigureTest, ResizeKeepsConstantImagesAndNearestKeepsCells) {
  ImageRgb8 flat(10, 6, 3, 77);
  const ImageRgb8 big = ResizeImage(flat, 33, 17);
  EXPECT_EQ(big.width(), 33);
  for (uint8_t v : big.vector()) EXPECT_EQ(v, 77);
  ImageRgb8 two(2, 1, 1);
  two.at(0, 0) = 0;
  two.at(1, 0) = 200;
  const ImageRgb8 up = ResizeImage(two, 8, 1, /*nearest=*/true);
  EXPECT_EQ(up.at(3, 0), 0);
  EXPECT_EQ(up.at(4, 0), 200);
}

TEST(FigureTest, RendersPanelsTitlesAndColourBars) {
  REGNET_REQUIRE_DISPLAY();
  ImageF zeros(40, 30, 1, 0.0f);
  Figure figure;
  figure.title = "test figure";
  figure.panels.push_back(ImagePanel::Rgb("checker", Checkerboard(64, 48)));
  figure.panels.push_back(
      ImagePanel::Scalar("zeros", zeros, ColorMap::kViridis, 0.0, 2.5, "err"));
  FigureOptions options;
  options.panel_width = 160;
  const FigureRender render = RenderFigure(figure, options);
  ASSERT_FALSE(render.image.empty());
  test::KeepForInspection(render.image, "figure");
  ASSERT_EQ(render.image_rects.size(), 2u);
  EXPECT_GT(test::CountColors(render.image), 20u) << "the figure looks blank";

  // The checkerboard panel shows both of its colours where they belong.
  const PixelRect r0 = render.image_rects[0];
  EXPECT_EQ(r0.width, 160);
  EXPECT_EQ(r0.height, 120);
  // Scaled by 2.5: source cell (0, 0) covers output [0, 20).
  EXPECT_NEAR(render.image.at(r0.x + 5, r0.y + 5, 0), 230, 2);
  EXPECT_NEAR(render.image.at(r0.x + 25, r0.y + 5, 1), 200, 2);

  // The scalar panel of zeros is the colour map's first colour: dark.
  const PixelRect r1 = render.image_rects[1];
  EXPECT_LT(test::MeanBrightness(render.image, r1.x + 2, r1.y + 2, r1.width - 4,
                                 r1.height - 4),
            60.0);
  const Rgb8 first = MapColor(ColorMap::kViridis, 0.0);
  EXPECT_NEAR(render.image.at(r1.x + 10, r1.y + 10, 0), first[0], 2);

  // The colour bar spans the stated range and draws the map's colours.
  EXPECT_DOUBLE_EQ(render.color_bar_ranges[1][0], 0.0);
  EXPECT_DOUBLE_EQ(render.color_bar_ranges[1][1], 2.5);
  EXPECT_TRUE(std::isnan(render.color_bar_ranges[0][0]));
  const PixelRect bar = render.color_bar_rects[1];
  ASSERT_GT(bar.width, 0);
  // The bar region holds colours beyond the background.
  ImageRgb8 crop(bar.width, bar.height, 3);
  for (int y = 0; y < bar.height; ++y) {
    for (int x = 0; x < bar.width; ++x) {
      for (int c = 0; c < 3; ++c)
        crop.at(x, y, c) = render.image.at(bar.x + x, bar.y + y, c);
    }
  }
  EXPECT_GT(test::CountColors(crop), 30u) << "the colour bar is missing";
}

TEST(FigureTest, WritesPngThatReadsBack) {
  REGNET_REQUIRE_DISPLAY();
  Figure figure;
  figure.panels.push_back(ImagePanel::Rgb("", Checkerboard(32, 32)));
  FigureOptions options;
  options.panel_width = 64;
  options.margin = 0;
  const std::string dir = test::MakeTempDir("regnet_viz");
  const std::string path = dir + "/sub/fig.png";
  WriteFigurePng(figure, options, path);
  const ImageRgb8 back = ReadPng(path);
  EXPECT_EQ(back.width(), 64);
  EXPECT_EQ(back.height(), 64);
  EXPECT_EQ(back, RenderFigure(figure, options).image);
}

TEST(FigureTest, WritesPdfAndSvgWithTextAsTextAndTheImages) {
  REGNET_REQUIRE_DISPLAY();
  Figure figure;
  figure.title = "vector figure (a < b & c)";
  figure.panels.push_back(ImagePanel::Rgb("checker", Checkerboard(64, 48)));
  ImageF ramp(40, 30, 1);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) ramp.at(x, y) = x / 39.0f;
  figure.panels.push_back(ImagePanel::Scalar("ramp", ramp, ColorMap::kCividis,
                                             0.0, 1.0, "error (% of width)"));
  FigureOutputOptions output;
  output.formats = ParseFigureFormats("pdf,svg");
  output.size = ParseFigureSize("17cm");
  const std::string dir = test::MakeTempDir("regnet_figure_vector");
  WriteFigure(figure, FigureOptions(), output, dir + "/fig.png");
  EXPECT_FALSE(fs::exists(dir + "/fig.png")) << "PNG was not asked for";

  // The PDF page is 17 cm wide (its panels scaled to fill it) and shows the
  // checkerboard's red.
  const auto page = test::PdfPageSize(dir + "/fig.pdf");
  EXPECT_NEAR(page[0], 17.0 / 2.54 * 72.0, 3.0);
  const ImageRgb8 rendered = test::RenderPdfPage(dir + "/fig.pdf");
  ASSERT_FALSE(rendered.empty());
  EXPECT_GT(test::CountColors(rendered), 30u) << "the PDF renders blank";
  int red = 0;
  for (int y = 0; y < rendered.height(); ++y) {
    for (int x = 0; x < rendered.width(); ++x)
      red += rendered.at(x, y, 0) > 200 && rendered.at(x, y, 1) < 80;
  }
  EXPECT_GT(red, 50) << "the PDF lacks the image panel";

  // The SVG: text elements for the titles and the colour bar, and the raster
  // of the panels as an embedded image.
  const std::string svg = dir + "/fig.svg";
  const std::string texts = test::SvgTexts(svg);
  EXPECT_NE(texts.find("vector figure (a &lt; b &amp; c)"), std::string::npos)
      << texts;
  EXPECT_NE(texts.find("error (% of width)"), std::string::npos) << texts;
  EXPECT_EQ(test::SvgCount(svg, "image"), 1);
  EXPECT_NE(ReadFile(svg).find("data:image/png;base64,iVBOR"),
            std::string::npos);
}

TEST(FigureTest, PhysicalSizeScalesTheWholeFigureToFit) {
  REGNET_REQUIRE_DISPLAY();
  Figure figure;
  figure.panels.push_back(ImagePanel::Rgb("a", Checkerboard(64, 64)));
  figure.panels.push_back(ImagePanel::Rgb("b", Checkerboard(64, 64)));
  const FigureOptions options;
  const ImageRgb8 own = RenderFigure(figure, options).image;
  FigureOutputOptions output;
  output.dpi = 72.0;
  const std::string dir = test::MakeTempDir("regnet_figure_size");
  // 10 cm at 72 dpi is 283 pixels; the height follows the figure's aspect.
  output.size = ParseFigureSize("10cm");
  WriteFigure(figure, options, output, dir + "/wide.png");
  const ImageRgb8 wide = ReadPng(dir + "/wide.png");
  EXPECT_NEAR(wide.width(), 283, 6);
  EXPECT_NEAR(wide.height(), 283.0 * own.height() / own.width(), 6);
  // 10 x 3 cm: the height (85 pixels) limits the scale.
  output.size = ParseFigureSize("10cm x 3cm");
  WriteFigure(figure, options, output, dir + "/flat.png");
  const ImageRgb8 flat = ReadPng(dir + "/flat.png");
  EXPECT_NEAR(flat.height(), 85, 4);
  EXPECT_NEAR(flat.width(), 85.0 * own.width() / own.height(), 6);
}

TEST(FigureTest, RejectsMalformedPanels) {
  Figure figure;
  EXPECT_THROW(RenderFigure(figure), Error);
  figure.panels.push_back(ImagePanel::Scalar("bad", ImageF(4, 4, 1),
                                             ColorMap::kGray, 1.0, 1.0, ""));
  EXPECT_THROW(RenderFigure(figure), Error);
}

}  // namespace
}  // namespace regnet
