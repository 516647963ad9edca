#include "viz/vtk_render.h"

#include <vtkPNGReader.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>

#include <cstring>
#include <filesystem>

#include "core/util/check.h"
#include "core/util/file_util.h"
#include "viz/display.h"
#include "viz/png.h"

namespace regnet {
namespace internal {

vtkSmartPointer<vtkRenderWindow> MakeOffscreenWindow(int width, int height,
                                                     const std::string& what) {
  RequireDisplay(what);
  REGNET_CHECK(width > 0 && height > 0 && width <= 8192 && height <= 8192)
      << what << ": render size must be in [1, 8192]^2, got " << width << "x"
      << height;
  auto window = vtkSmartPointer<vtkRenderWindow>::New();
  window->SetDisplayId(SharedDisplayHandle());
  window->SetOffScreenRendering(1);
  window->SetMultiSamples(0);
  window->SetSize(width, height);
  return window;
}

ImageRgb8 CaptureWindow(vtkRenderWindow* window) {
  window->Render();
  auto grab = vtkSmartPointer<vtkWindowToImageFilter>::New();
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->ShouldRerenderOff();
  grab->Update();
  vtkImageData* data = grab->GetOutput();
  int dims[3];
  data->GetDimensions(dims);
  REGNET_CHECK(data->GetNumberOfScalarComponents() == 3 &&
               data->GetScalarType() == VTK_UNSIGNED_CHAR)
      << "render window capture is not RGB8";
  ImageRgb8 out(dims[0], dims[1], 3);
  const auto* src = static_cast<const uint8_t*>(data->GetScalarPointer());
  const size_t row = static_cast<size_t>(dims[0]) * 3;
  for (int y = 0; y < dims[1]; ++y) {
    std::memcpy(out.data() + row * y, src + row * (dims[1] - 1 - y), row);
  }
  return out;
}

vtkSmartPointer<vtkImageData> ToVtkImage(const ImageRgb8& image) {
  REGNET_CHECK(image.channels() == 3 || image.channels() == 1)
      << "expected an RGB8 or grey image, got " << image.channels()
      << " channels";
  auto data = vtkSmartPointer<vtkImageData>::New();
  data->SetDimensions(image.width(), image.height(), 1);
  data->AllocateScalars(VTK_UNSIGNED_CHAR, image.channels());
  auto* dst = static_cast<uint8_t*>(data->GetScalarPointer());
  const size_t row = static_cast<size_t>(image.width()) * image.channels();
  for (int y = 0; y < image.height(); ++y) {
    std::memcpy(dst + row * (image.height() - 1 - y), image.data() + row * y,
                row);
  }
  return data;
}

vtkSmartPointer<vtkLookupTable> MakeLookupTable(ColorMap map, double lo,
                                                double hi) {
  REGNET_CHECK(hi > lo) << "colour range must have hi > lo, got [" << lo << ", "
                        << hi << "]";
  const int n = 256;
  auto lut = vtkSmartPointer<vtkLookupTable>::New();
  lut->SetNumberOfTableValues(n);
  lut->Build();
  const auto colors = SampleColorMap(map, n);
  for (int i = 0; i < n; ++i) {
    lut->SetTableValue(i, colors[i][0] / 255.0, colors[i][1] / 255.0,
                       colors[i][2] / 255.0, 1.0);
  }
  lut->SetTableRange(lo, hi);
  return lut;
}

}  // namespace internal

void WritePng(const ImageRgb8& image, const std::string& path) {
  REGNET_CHECK(!image.empty())
      << path << ": cannot write an empty image as PNG";
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  AtomicOutput out(path);
  auto writer = vtkSmartPointer<vtkPNGWriter>::New();
  writer->SetInputData(internal::ToVtkImage(image));
  writer->SetFileName(out.tmp_path().c_str());
  writer->Write();
  REGNET_CHECK(writer->GetErrorCode() == 0 &&
               std::filesystem::exists(out.tmp_path()))
      << path << ": writing the PNG failed";
  out.Commit();
}

ImageRgb8 ReadPng(const std::string& path) {
  REGNET_CHECK(IsFile(path)) << path << ": no such PNG file";
  auto reader = vtkSmartPointer<vtkPNGReader>::New();
  REGNET_CHECK(reader->CanReadFile(path.c_str())) << path << ": not a PNG file";
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkImageData* data = reader->GetOutput();
  int dims[3];
  data->GetDimensions(dims);
  const int nc = data->GetNumberOfScalarComponents();
  REGNET_CHECK(data->GetScalarType() == VTK_UNSIGNED_CHAR && nc >= 1 && nc <= 4)
      << path << ": only 8-bit PNGs are supported";
  ImageRgb8 out(dims[0], dims[1], 3);
  const auto* src = static_cast<const uint8_t*>(data->GetScalarPointer());
  for (int y = 0; y < dims[1]; ++y) {
    const uint8_t* row =
        src + static_cast<size_t>(dims[1] - 1 - y) * dims[0] * nc;
    for (int x = 0; x < dims[0]; ++x) {
      for (int c = 0; c < 3; ++c) {
        out.at(x, y, c) = row[x * nc + (nc >= 3 ? c : 0)];
      }
    }
  }
  return out;
}

}  // namespace regnet
