#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/geometry/image.h"
#include "viz/color_map.h"
#include "viz/figure_output.h"

namespace regnet {

// A line segment drawn over a panel, in the panel image's continuous pixel
// coordinates (x right, y down, the image spans [0, W] x [0, H]).
struct OverlayLine {
  double x0 = 0.0;
  double y0 = 0.0;
  double x1 = 0.0;
  double y1 = 0.0;
};

// One image of a figure: an RGB image shown as is, or a scalar image coloured
// with a colour map over [min, max], optionally with a colour bar spanning that
// range.
struct ImagePanel {
  // Shown above the image.
  std::string title;
  // RGB8 image; when non-empty it is shown and `scalar` is ignored.
  ImageRgb8 rgb;
  // Single-channel values coloured by `color_map` over [min, max]; non-finite
  // values are drawn grey. A panel with neither image is an empty cell of the
  // grid.
  ImageF scalar;
  // Colour map and range of `scalar` (and of its colour bar).
  ColorMap color_map = ColorMap::kViridis;
  double min = 0.0;
  double max = 1.0;
  // Draw a vertical colour bar spanning [min, max] right of the image.
  bool color_bar = false;
  // Title of the colour bar (e.g. "|I1 - I2w|", "depth (m)").
  std::string color_bar_title;
  // Nearest-neighbour scaling (crisp cells, for grids) instead of bilinear.
  bool nearest = false;
  // Axis annotation below / left of the image: labels and the value range at
  // the image edges. Shown when x_label or y_label is non-empty.
  std::string x_label;
  std::string y_label;
  double x_min = 0.0;
  double x_max = 1.0;
  double y_min = 0.0;  // value at the bottom edge
  double y_max = 1.0;  // value at the top edge
  // Segments drawn over the image (arrows, markers), in `overlay_color`.
  std::vector<OverlayLine> overlay;
  Rgb8 overlay_color = {255, 255, 255};

  // The convenience constructors of the two kinds.
  static ImagePanel Rgb(std::string title, ImageRgb8 image);
  static ImagePanel Scalar(std::string title, ImageF values, ColorMap map,
                           double min, double max, std::string color_bar_title);
};

// A figure: a title over a grid of panels, filled row by row.
struct Figure {
  std::string title;
  std::vector<ImagePanel> panels;
};

struct FigureOptions {
  // Panels per row.
  int columns = 2;
  // Width in pixels each image is scaled to (its height follows its aspect
  // ratio).
  int panel_width = 320;
  // Font sizes (pixels) of the figure title and of the panel titles.
  int title_font_size = 18;
  int panel_title_font_size = 14;
  // Width reserved right of a panel for its colour bar and labels.
  int color_bar_width = 90;
  // Space between cells and around the figure.
  int margin = 10;
  // Width of the overlay segments in pixels.
  double overlay_line_width = 1.5;
  // Background and text colours.
  Rgb8 background = {255, 255, 255};
  Rgb8 text_color = {0, 0, 0};

  void Check() const;
};

// A rectangle of the rendered figure, top-left origin, in output pixels.
struct PixelRect {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
};

// A rendered figure and where things ended up, so tests can assert content.
struct FigureRender {
  ImageRgb8 image;
  // Per panel: where its (scaled) image lies in `image`; empty for empty cells.
  std::vector<PixelRect> image_rects;
  // Per panel: where its colour bar lies (empty when it has none).
  std::vector<PixelRect> color_bar_rects;
  // Per panel: the range of the colour bar's lookup table read back from VTK
  // after rendering ({NaN, NaN} when the panel has no colour bar).
  std::vector<std::array<double, 2>> color_bar_ranges;
};

// Renders the figure offscreen into memory. Throws regnet::Error when there is
// no X display (see viz/display.h) or a panel is malformed.
FigureRender RenderFigure(const Figure& figure,
                          const FigureOptions& options = {});

// Renders and writes a PNG (atomically).
void WriteFigurePng(const Figure& figure, const FigureOptions& options,
                    const std::string& png_path);

// Writes the figure in every format of `output` (FigurePath(path, format)),
// atomically. The sizes of `options` are points at the figure's own size;
// with a physical size the whole figure, text included, is scaled to fill
// its width (and fit its height when given). PDF and SVG pages hold the text
// as text over a raster of the rest.
void WriteFigure(const Figure& figure, const FigureOptions& options,
                 const FigureOutputOptions& output, const std::string& path);

// Resizes an image of any channel count (bilinear, or nearest when asked).
ImageRgb8 ResizeImage(const ImageRgb8& image, int width, int height,
                      bool nearest = false);

}  // namespace regnet
