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

#include <algorithm>
#include <array>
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

// About five ticks at 1, 2 or 5 times a power of ten over [lo, hi] (VTK's own
// choice counts pixels and crowds a chart rendered at a high DPI).
void SetNiceTicks(vtkAxis* axis, double lo, double hi, bool fixed) {
  if (!(hi > lo)) return;
  const double rough = (hi - lo) / 5.0;
  const double power = std::pow(10.0, std::floor(std::log10(rough)));
  double step = 10.0 * power;
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * power >= rough) {
      step = m * power;
      break;
    }
  }
  if (!fixed) {
    lo = std::floor(lo / step) * step;
    hi = std::ceil(hi / step) * step;
  }
  auto positions = vtkSmartPointer<vtkDoubleArray>::New();
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step;
       t += step) {
    positions->InsertNextValue(std::fabs(t) < 1e-12 * step ? 0.0 : t);
  }
  axis->SetBehavior(vtkAxis::FIXED);
  axis->SetRange(lo, hi);
  axis->SetCustomTickPositions(positions);
}

// The range of one coordinate of every series.
std::array<double, 2> DataRange(const LineChartSpec& spec, bool y) {
  std::array<double, 2> r = {INFINITY, -INFINITY};
  for (const LineSeries& s : spec.series) {
    for (double v : y ? s.y : s.x) {
      r[0] = std::min(r[0], v);
      r[1] = std::max(r[1], v);
    }
  }
  return r;
}

// Font sizes of a chart: pixels at its own size, or points on a page of a
// physical size (the sizes of paper figures).
struct ChartFonts {
  int title = 18;
  int axis_title = 15;
  int labels = 13;
  int legend = 12;  // VTK's own legend font size
};
constexpr ChartFonts kPaperFonts = {10, 9, 8, 8};

// The chart on a canvas of width x height pixels, font sizes and line widths
// multiplied by `scale` (pixels per point). A chart for a physical size gets
// the paper fonts and ticks spaced for its labels (Wilkinson's algorithm)
// rather than for its pixels.
ChartScene BuildChart(const LineChartSpec& spec, int width, int height,
                      double scale, bool sized) {
  auto window =
      internal::MakeOffscreenWindow(width, height, "rendering a chart");
  ChartScene scene;
  scene.view = vtkSmartPointer<vtkContextView>::New();
  scene.view->SetRenderWindow(window);
  scene.view->GetRenderer()->SetBackground(1.0, 1.0, 1.0);

  const ChartFonts fonts = sized ? kPaperFonts : ChartFonts();
  auto chart = vtkSmartPointer<vtkChartXY>::New();
  scene.chart = chart;
  scene.view->GetScene()->AddItem(chart);
  chart->SetTitle(spec.title);
  SetFontSize(chart->GetTitleProperties(), fonts.title, scale);
  chart->GetTitleProperties()->SetColor(0, 0, 0);
  chart->SetShowLegend(spec.show_legend);
  if (spec.show_legend) {
    chart->GetLegend()->SetHorizontalAlignment(vtkChartLegend::RIGHT);
    chart->GetLegend()->SetVerticalAlignment(vtkChartLegend::BOTTOM);
    if (scale != 1.0 || sized) {
      SetFontSize(chart->GetLegend()->GetLabelProperties(), fonts.legend,
                  scale);
    }
  }
  vtkAxis* x_axis = chart->GetAxis(vtkAxis::BOTTOM);
  vtkAxis* y_axis = chart->GetAxis(vtkAxis::LEFT);
  x_axis->SetTitle(spec.x_label);
  y_axis->SetTitle(spec.y_label);
  for (vtkAxis* axis : {x_axis, y_axis}) {
    SetFontSize(axis->GetTitleProperties(), fonts.axis_title, scale);
    SetFontSize(axis->GetLabelProperties(), fonts.labels, scale);
  }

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
  if (scale != 1.0 || sized) {
    const auto xr = std::isnan(spec.x_min)
                        ? DataRange(spec, false)
                        : std::array<double, 2>{spec.x_min, spec.x_max};
    const auto yr = std::isnan(spec.y_min)
                        ? DataRange(spec, true)
                        : std::array<double, 2>{spec.y_min, spec.y_max};
    SetNiceTicks(x_axis, xr[0], xr[1], !std::isnan(spec.x_min));
    SetNiceTicks(y_axis, yr[0], yr[1], !std::isnan(spec.y_min));
  }
  return scene;
}

}  // namespace

ChartRender RenderLineChartImage(const LineChartSpec& spec) {
  spec.Check();
  const ChartScene scene =
      BuildChart(spec, spec.width, spec.height, 1.0, /*sized=*/false);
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
                                  canvas.pixels_per_point,
                                  output.size.width_cm > 0.0));
        return vtkSmartPointer<vtkRenderWindow>(
            keep.back().view->GetRenderWindow());
      },
      path);
}

}  // namespace regnet
