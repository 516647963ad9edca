#include "viz/chart.h"

#include <gtest/gtest.h>

#include "core/util/check.h"
#include "tests/test_util.h"
#include "tests/viz/viz_test_util.h"
#include "viz/png.h"

namespace regnet {
namespace {

LineChartSpec CdfSpec() {
  LineChartSpec spec;
  spec.title = "cumulative distribution";
  spec.x_label = "reprojection error (% of width)";
  spec.y_label = "fraction of trials";
  LineSeries initial{"initial", {0, 10, 20, 30}, {0.0, 0.2, 0.6, 1.0}};
  initial.dashed = true;
  LineSeries method{"regnet", {0, 10, 20, 30}, {0.3, 0.8, 0.95, 1.0}};
  method.has_color = true;
  method.color = {255, 0, 0};
  spec.series = {initial, method};
  spec.x_min = 0;
  spec.x_max = 30;
  spec.y_min = 0;
  spec.y_max = 1;
  spec.width = 400;
  spec.height = 300;
  return spec;
}

TEST(ChartTest, CheckRejectsMismatchedSeries) {
  LineChartSpec spec = CdfSpec();
  spec.series[1].y.pop_back();
  EXPECT_THROW(spec.Check(), Error);
  spec = CdfSpec();
  spec.series.clear();
  EXPECT_THROW(spec.Check(), Error);
  spec = CdfSpec();
  spec.x_max = 0;
  EXPECT_THROW(spec.Check(), Error);
}

TEST(ChartTest, RendersSeriesOnFixedAxes) {
  REGNET_REQUIRE_DISPLAY();
  const ChartRender render = RenderLineChartImage(CdfSpec());
  ASSERT_EQ(render.image.width(), 400);
  ASSERT_EQ(render.image.height(), 300);
  test::KeepForInspection(render.image, "chart");
  EXPECT_EQ(render.num_plots, 2);
  EXPECT_DOUBLE_EQ(render.x_range[0], 0.0);
  EXPECT_DOUBLE_EQ(render.x_range[1], 30.0);
  EXPECT_DOUBLE_EQ(render.y_range[1], 1.0);
  EXPECT_GT(test::CountColors(render.image), 10u);
  // The explicitly red series is drawn.
  int red = 0;
  for (int y = 0; y < render.image.height(); ++y) {
    for (int x = 0; x < render.image.width(); ++x) {
      red += render.image.at(x, y, 0) > 200 && render.image.at(x, y, 1) < 60 &&
             render.image.at(x, y, 2) < 60;
    }
  }
  EXPECT_GT(red, 100);
}

TEST(ChartTest, WritesPng) {
  REGNET_REQUIRE_DISPLAY();
  const std::string path = test::MakeTempDir("regnet_chart") + "/cdf.png";
  RenderLineChart(CdfSpec(), path);
  EXPECT_EQ(ReadPng(path).width(), 400);
}

TEST(ChartTest, DefaultPaletteIsOkabeIto) {
  const std::vector<Rgb8> okabe_ito = {
      {0, 114, 178}, {213, 94, 0},   {0, 158, 115}, {204, 121, 167},
      {230, 159, 0}, {86, 180, 233}, {0, 0, 0},     {240, 228, 66}};
  EXPECT_EQ(ChartPalette(), okabe_ito);
}

TEST(ChartTest, SeriesWithoutColourAreDrawnInThePalette) {
  REGNET_REQUIRE_DISPLAY();
  LineChartSpec spec = CdfSpec();
  spec.series[1].has_color = false;
  spec.series[0].dashed = false;
  spec.line_width = 4.0;
  const ImageRgb8 image = RenderLineChartImage(spec).image;
  for (int k = 0; k < 2; ++k) {
    const Rgb8 c = ChartPalette()[k];
    int hits = 0;
    for (int y = 0; y < image.height(); ++y) {
      for (int x = 0; x < image.width(); ++x) {
        hits += std::abs(image.at(x, y, 0) - c[0]) < 12 &&
                std::abs(image.at(x, y, 1) - c[1]) < 12 &&
                std::abs(image.at(x, y, 2) - c[2]) < 12;
      }
    }
    EXPECT_GT(hits, 50) << "series " << k << " is not in palette colour " << k;
  }
}

TEST(ChartTest, WritesPdfAndSvgWithTextAsText) {
  REGNET_REQUIRE_DISPLAY();
  const std::string dir = test::MakeTempDir("regnet_chart_vector");
  FigureOutputOptions output;
  output.formats = ParseFigureFormats("png,pdf,svg");
  output.size = ParseFigureSize("12cm x 9cm");
  WriteLineChart(CdfSpec(), output, dir + "/cdf.png");

  // PNG at 300 dpi: 12 cm = 1417 pixels.
  EXPECT_EQ(ReadPng(dir + "/cdf.png").width(), 1417);
  // PDF: a 12 x 9 cm page that renders to something beyond a blank page.
  const auto page = test::PdfPageSize(dir + "/cdf.pdf");
  EXPECT_NEAR(page[0], 12.0 / 2.54 * 72.0, 1.0);
  EXPECT_NEAR(page[1], 9.0 / 2.54 * 72.0, 1.0);
  const ImageRgb8 rendered = test::RenderPdfPage(dir + "/cdf.pdf");
  ASSERT_FALSE(rendered.empty());
  EXPECT_GT(test::CountColors(rendered), 10u) << "the PDF renders blank";
  // SVG: well-formed XML whose <text> elements hold the labels.
  const std::string texts = test::SvgTexts(dir + "/cdf.svg");
  EXPECT_GT(test::SvgCount(dir + "/cdf.svg", "text"), 3);
  EXPECT_NE(texts.find("cumulative distribution"), std::string::npos) << texts;
  EXPECT_NE(texts.find("fraction of trials"), std::string::npos) << texts;
}

}  // namespace
}  // namespace regnet
