#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/geometry/image.h"
#include "viz/color_map.h"
#include "viz/figure_output.h"

namespace regnet {

// A height map z = f(x, y) on a regular grid drawn as a coloured 3-D surface
// (vtkWarpScalar), e.g. an energy landscape slice.
struct SurfaceSpec {
  // Grid size; values[i + nx * j] is at x index i, y index j.
  int nx = 0;
  int ny = 0;
  // Non-finite values leave a hole.
  std::vector<double> values;
  // Axis ranges shown on the axes (the grid spans them).
  double x_min = 0.0;
  double x_max = 1.0;
  double y_min = 0.0;
  double y_max = 1.0;
  std::string x_label = "x";
  std::string y_label = "y";
  std::string value_label = "value";
  std::string title;
  ColorMap color_map = ColorMap::kViridis;
  // Height of the surface relative to its (unit) width.
  double height_scale = 0.5;
  // Viewpoint: orbit about the vertical axis and elevation above the grid
  // plane, degrees.
  double azimuth_deg = -30.0;
  double elevation_deg = 35.0;
  // Output size in pixels.
  int width = 640;
  int height = 480;

  void Check() const;
};

struct SurfaceRender {
  ImageRgb8 image;
  // The colour / height range of the finite values, read back from the mapper.
  std::array<double, 2> value_range = {0.0, 0.0};
  // Cells drawn (quads with four finite corners).
  int num_cells = 0;
};

// Renders offscreen into memory; throws regnet::Error without a display or when
// no value is finite.
SurfaceRender RenderSurface(const SurfaceSpec& spec);

// Writes the surface in every format of `output` (FigurePath(path, format)),
// atomically; the vector pages hold the text as text.
void WriteSurface(const SurfaceSpec& spec, const FigureOutputOptions& output,
                  const std::string& path);

}  // namespace regnet
