#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "core/geometry/image.h"
#include "viz/color_map.h"
#include "viz/figure_output.h"

namespace regnet {

// One curve of an XY line chart.
struct LineSeries {
  // Legend entry.
  std::string name;
  // Points in drawing order; x and y have the same length (>= 1).
  std::vector<double> x;
  std::vector<double> y;
  // Dashed line (e.g. the initial-error reference curve of a CDF).
  bool dashed = false;
  // Draw a marker at each point (e.g. success ratio per bin).
  bool markers = false;
  // Explicit colour; when false the chart's palette is used in series order.
  bool has_color = false;
  Rgb8 color = {0, 0, 0};
};

// An XY line chart (vtkChartXY): e.g. the cumulative distribution of final
// errors with the initial errors as the reference, or the success ratio per
// initial-error bin with one series per method (docs/PROTOCOL.md section 3).
struct LineChartSpec {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<LineSeries> series;
  // Output size in pixels (points on a vector page).
  int width = 800;
  int height = 600;
  // Axis ranges; NaN = fit the data.
  double x_min = std::numeric_limits<double>::quiet_NaN();
  double x_max = std::numeric_limits<double>::quiet_NaN();
  double y_min = std::numeric_limits<double>::quiet_NaN();
  double y_max = std::numeric_limits<double>::quiet_NaN();
  // Show the legend (series names).
  bool show_legend = true;
  // Line width in pixels.
  double line_width = 2.0;

  // Throws regnet::Error for empty or mismatched series, or a bad size / range.
  void Check() const;
};

// A rendered chart and what VTK made of it (for tests).
struct ChartRender {
  ImageRgb8 image;
  // Plots in the chart.
  int num_plots = 0;
  // Axis ranges after rendering (bottom axis, left axis).
  std::array<double, 2> x_range = {0.0, 0.0};
  std::array<double, 2> y_range = {0.0, 0.0};
};

// Renders the chart offscreen into memory; throws regnet::Error without a
// display.
ChartRender RenderLineChartImage(const LineChartSpec& spec);

// Renders the chart and writes it as a PNG (atomically).
void RenderLineChart(const LineChartSpec& spec, const std::string& png_path);

// Writes the chart in every format of `output` (FigurePath(path, format)),
// atomically: PNG, and PDF / SVG through vtkGL2PSExporter (text as text,
// lines as vectors). Font sizes are points at the chart's own size (width x
// height pixels = points); at a physical size the chart gets the font sizes
// of paper figures (10 pt title, 8-9 pt axes).
void WriteLineChart(const LineChartSpec& spec,
                    const FigureOutputOptions& output, const std::string& path);

// The default series colours, in order: the Okabe-Ito palette (blue,
// vermillion, bluish green, reddish purple, orange, sky blue, black, yellow),
// safe for colour-blind readers.
const std::vector<Rgb8>& ChartPalette();

}  // namespace regnet
