#pragma once

// Private to viz: VTK helpers shared by the viz translation units. Never
// include this from another module (public viz headers speak core types only).

#include <vtkImageData.h>
#include <vtkLookupTable.h>
#include <vtkRenderWindow.h>
#include <vtkSmartPointer.h>

#include <functional>
#include <string>

#include "core/geometry/image.h"
#include "viz/color_map.h"
#include "viz/figure_output.h"

namespace regnet {
namespace internal {

// An offscreen render window of w x h pixels without multisampling (so that
// what is drawn is what tests read back). Calls RequireDisplay(what) first.
vtkSmartPointer<vtkRenderWindow> MakeOffscreenWindow(int width, int height,
                                                     const std::string& what);

// Renders the window and reads its colour buffer into a top-row-first RGB8
// image.
ImageRgb8 CaptureWindow(vtkRenderWindow* window);

// An RGB8 image as vtkImageData (VTK's rows run bottom to top, so rows are
// flipped).
vtkSmartPointer<vtkImageData> ToVtkImage(const ImageRgb8& image);

// A 256-entry lookup table of `map` over [lo, hi].
vtkSmartPointer<vtkLookupTable> MakeLookupTable(ColorMap map, double lo,
                                                double hi);

// Writes what `window` shows to `path` in `format`, atomically. PNG: the
// colour buffer. PDF and SVG: vtkGL2PSExporter, the text as text and the rest
// as one raster image of the window; the PDF page is the window's size in
// points, the SVG page the window's size / pixels_per_point (its raster at
// that resolution: Debian's GL2PS cannot embed images in SVG, so the window,
// captured with its text hidden, is embedded here).
void WriteWindow(vtkRenderWindow* window, FigureFormat format,
                 double pixels_per_point, const std::string& path);

// Builds a window for a canvas (see CanvasFor).
using WindowBuilder =
    std::function<vtkSmartPointer<vtkRenderWindow>(const FigureCanvas&)>;

// Writes one file per format of `output` (FigurePath(path, format)): builds
// the window for that format's canvas of a figure of own size own_width x
// own_height and writes it with WriteWindow. PDF pages are built at one pixel
// per point (GL2PS makes the page the window's size).
void WriteFigureFiles(const FigureOutputOptions& output, int own_width,
                      int own_height, const WindowBuilder& build,
                      const std::string& path);

}  // namespace internal
}  // namespace regnet
