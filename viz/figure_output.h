#pragma once

#include <string>
#include <vector>

namespace regnet {

// The file formats a figure is written in: a raster PNG, or a vector page
// (PDF, SVG) with its text as text (selectable, editable in a vector editor).
enum class FigureFormat { kPng, kPdf, kSvg };

// "png", "pdf", "svg".
const char* FigureFormatName(FigureFormat format);

// A comma list of png, pdf, svg (e.g. "png,pdf,svg"), duplicates dropped;
// throws regnet::Error for other names or an empty list.
std::vector<FigureFormat> ParseFigureFormats(const std::string& list);

// The physical size of a figure, parsed from "17cm x 9cm", "6.5in x 3.5in",
// "170mm x 90mm" or a width alone ("17cm": the height follows the figure's
// aspect ratio). Throws regnet::Error naming the text otherwise.
struct FigureSize {
  double width_cm = 0.0;
  double height_cm = 0.0;  // 0 = follows the aspect ratio
};
FigureSize ParseFigureSize(const std::string& text);

// How and how big each figure is written.
struct FigureOutputOptions {
  // One file per format, named by the figure's path with the format's
  // extension (basin.png -> basin.pdf, basin.svg).
  std::vector<FigureFormat> formats = {FigureFormat::kPng};
  // Physical size; width 0 = the figure's own size in pixels, laid out as
  // points (a 800 x 600 chart is a 800 x 600 pt page, 13 px labels are 13 pt).
  // With a size, font sizes stay in points and the pictures fill the page.
  FigureSize size;
  // Resolution of PNGs and of the raster parts (images, 3-D views) of vector
  // pages, dots per inch; 0 = 72 (one pixel per point) without a size, 300
  // with one.
  double dpi = 0.0;

  void Check() const;
  // Whether `format` is among the formats.
  bool Writes(FigureFormat format) const;
  // Pixels per point of the raster parts: dpi / 72.
  double PixelsPerPoint() const;
};

// The file of `path` for `format`: its extension replaced.
std::string FigurePath(const std::string& path, FigureFormat format);

// One rendering of a figure: its size in pixels and the factor by which font
// sizes, line widths and margins (given in points at the figure's own size)
// are multiplied. Vector pages are rendered at pixels_per_point too and come
// out at width / pixels_per_point points.
struct FigureCanvas {
  int width = 0;
  int height = 0;
  double pixels_per_point = 1.0;
};

// The canvas of a figure whose own size is own_width x own_height pixels at
// one pixel per point.
FigureCanvas CanvasFor(const FigureOutputOptions& options, int own_width,
                       int own_height);

}  // namespace regnet
