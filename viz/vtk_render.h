#pragma once

// Private to viz: VTK helpers shared by the viz translation units. Never
// include this from another module (public viz headers speak core types only).

#include <vtkImageData.h>
#include <vtkLookupTable.h>
#include <vtkRenderWindow.h>
#include <vtkSmartPointer.h>

#include <string>

#include "core/geometry/image.h"
#include "viz/color_map.h"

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

}  // namespace internal
}  // namespace regnet
