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

}  // namespace
}  // namespace regnet
