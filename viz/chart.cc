#include "viz/chart.h"

#include <vtkAxis.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDoubleArray.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkPlotPoints.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>

#include <cmath>

#include "core/util/check.h"
#include "viz/png.h"
#include "viz/vtk_render.h"

namespace regnet {

const std::vector<Rgb8>& ChartPalette() {
  // Okabe & Ito (2008), "Color Universal Design": told apart with every
  // common colour-vision deficiency. Yellow comes last (weak on white).
  static const std::vector<Rgb8> kPalette = {
      {0, 114, 178}, {213, 94, 0},   {0, 158, 115}, {204, 121, 167},
      {230, 159, 0}, {86, 180, 233}, {0, 0, 0},     {240, 228, 66}};
  return kPalette;
}

void LineChartSpec::Check() const {
  REGNET_CHECK(width >= 64 && height >= 64 && width <= 8192 && height <= 8192)
      << "chart '" << title << "': size must be in [64, 8192]^2, got " << width
      << "x" << height;
  REGNET_CHECK(!series.empty()) << "chart '" << title << "' has no series";
  for (const LineSeries& s : series) {
    REGNET_CHECK(!s.x.empty() && s.x.size() == s.y.size())
        << "chart '" << title << "', series '" << s.name
        << "': x and y need the "
        << "same non-zero length, got " << s.x.size() << " and " << s.y.size();
  }
  REGNET_CHECK(std::isnan(x_min) == std::isnan(x_max) &&
               std::isnan(y_min) == std::isnan(y_max))
      << "chart '" << title << "': give both ends of an axis range or neither";
  REGNET_CHECK((std::isnan(x_min) || x_max > x_min) &&
               (std::isnan(y_min) || y_max > y_min))
      << "chart '" << title << "': an axis range is empty";
  REGNET_CHECK(line_width > 0.0)
      << "chart '" << title << "': line width must be > 0";
}

namespace {

// A chart's window and what tests read back from it.
struct ChartScene {
  vtkSmartPointer<vtkContextView> view;
  vtkSmartPointer<vtkChartXY> chart;
};

void SetFontSize(vtkTextProperty* prop, int points, double scale) {
  prop->SetFontSize(static_cast<int>(std::lround(points * scale)));
}

// The chart on a canvas of width x height pixels, font sizes and line widths
// multiplied by `scale` (pixels per point).
ChartScene BuildChart(const LineChartSpec& spec, int width, int height,
                      double scale) {
  auto window =
      internal::MakeOffscreenWindow(width, height, "rendering a chart");
  ChartScene scene;
  scene.view = vtkSmartPointer<vtkContextView>::New();
  scene.view->SetRenderWindow(window);
  scene.view->GetRenderer()->SetBackground(1.0, 1.0, 1.0);

  auto chart = vtkSmartPointer<vtkChartXY>::New();
  scene.chart = chart;
  scene.view->GetScene()->AddItem(chart);
  chart->SetTitle(spec.title);
  SetFontSize(chart->GetTitleProperties(), 18, scale);
  chart->GetTitleProperties()->SetColor(0, 0, 0);
  chart->SetShowLegend(spec.show_legend);
  if (spec.show_legend) {
    chart->GetLegend()->SetHorizontalAlignment(vtkChartLegend::RIGHT);
    chart->GetLegend()->SetVerticalAlignment(vtkChartLegend::BOTTOM);
    // 12 is VTK's own legend font size.
    if (scale != 1.0)
      SetFontSize(chart->GetLegend()->GetLabelProperties(), 12, scale);
  }
  vtkAxis* x_axis = chart->GetAxis(vtkAxis::BOTTOM);
  vtkAxis* y_axis = chart->GetAxis(vtkAxis::LEFT);
  x_axis->SetTitle(spec.x_label);
  y_axis->SetTitle(spec.y_label);
  SetFontSize(x_axis->GetTitleProperties(), 15, scale);
  SetFontSize(y_axis->GetTitleProperties(), 15, scale);
  SetFontSize(x_axis->GetLabelProperties(), 13, scale);
  SetFontSize(y_axis->GetLabelProperties(), 13, scale);

  const auto& palette = ChartPalette();
  for (size_t i = 0; i < spec.series.size(); ++i) {
    const LineSeries& s = spec.series[i];
    auto table = vtkSmartPointer<vtkTable>::New();
    auto xs = vtkSmartPointer<vtkDoubleArray>::New();
    xs->SetName("x");
    auto ys = vtkSmartPointer<vtkDoubleArray>::New();
    // vtkTable needs distinct, non-empty column names; the legend shows the y
    // name.
    ys->SetName(s.name.empty() ? ("series " + std::to_string(i + 1)).c_str()
                               : s.name.c_str());
    for (size_t k = 0; k < s.x.size(); ++k) {
      xs->InsertNextValue(s.x[k]);
      ys->InsertNextValue(s.y[k]);
    }
    table->AddColumn(xs);
    table->AddColumn(ys);
    vtkPlot* plot = chart->AddPlot(vtkChart::LINE);
    plot->SetInputData(table, 0, 1);
    const Rgb8 c = s.has_color ? s.color : palette[i % palette.size()];
    plot->SetColor(c[0], c[1], c[2], 255);
    plot->SetWidth(static_cast<float>(spec.line_width * scale));
    if (s.dashed) plot->GetPen()->SetLineType(vtkPen::DASH_LINE);
    if (auto* points = vtkPlotPoints::SafeDownCast(plot)) {
      points->SetMarkerStyle(s.markers ? vtkPlotPoints::CIRCLE
                                       : vtkPlotPoints::NONE);
    }
  }
  if (!std::isnan(spec.x_min)) {
    x_axis->SetBehavior(vtkAxis::FIXED);
    x_axis->SetRange(spec.x_min, spec.x_max);
  }
  if (!std::isnan(spec.y_min)) {
    y_axis->SetBehavior(vtkAxis::FIXED);
    y_axis->SetRange(spec.y_min, spec.y_max);
  }
  return scene;
}

}  // namespace

ChartRender RenderLineChartImage(const LineChartSpec& spec) {
  spec.Check();
  const ChartScene scene = BuildChart(spec, spec.width, spec.height, 1.0);
  vtkChartXY* chart = scene.chart;
  ChartRender result;
  result.image = internal::CaptureWindow(scene.view->GetRenderWindow());
  result.num_plots = static_cast<int>(chart->GetNumberOfPlots());
  vtkAxis* x_axis = chart->GetAxis(vtkAxis::BOTTOM);
  vtkAxis* y_axis = chart->GetAxis(vtkAxis::LEFT);
  result.x_range = {x_axis->GetMinimum(), x_axis->GetMaximum()};
  result.y_range = {y_axis->GetMinimum(), y_axis->GetMaximum()};
  return result;
}

void RenderLineChart(const LineChartSpec& spec, const std::string& png_path) {
  WritePng(RenderLineChartImage(spec).image, png_path);
}

void WriteLineChart(const LineChartSpec& spec,
                    const FigureOutputOptions& output,
                    const std::string& path) {
  spec.Check();
  std::vector<ChartScene> keep;
  internal::WriteFigureFiles(
      output, spec.width, spec.height,
      [&](const FigureCanvas& canvas) {
        keep.push_back(BuildChart(spec, canvas.width, canvas.height,
                                  canvas.pixels_per_point));
        return vtkSmartPointer<vtkRenderWindow>(
            keep.back().view->GetRenderWindow());
      },
      /*context_scene=*/true, path);
}

}  // namespace regnet
