#include "viz/vtk_render.h"

#include <fcntl.h>
#include <unistd.h>
#include <vtkCubeAxesActor.h>
#include <vtkGL2PSExporter.h>
#include <vtkPNGReader.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkProp.h>
#include <vtkPropCollection.h>
#include <vtkRenderer.h>
#include <vtkRendererCollection.h>
#include <vtkScalarBarActor.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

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

namespace {

// The text properties of the window's text actors, colour bars and cube axes.
std::vector<vtkTextProperty*> TextProperties(vtkRenderWindow* window) {
  std::vector<vtkTextProperty*> props;
  vtkRendererCollection* renderers = window->GetRenderers();
  renderers->InitTraversal();
  while (vtkRenderer* r = renderers->GetNextItem()) {
    vtkPropCollection* view_props = r->GetViewProps();
    view_props->InitTraversal();
    while (vtkProp* prop = view_props->GetNextProp()) {
      if (auto* text = vtkTextActor::SafeDownCast(prop)) {
        props.push_back(text->GetTextProperty());
      } else if (auto* bar = vtkScalarBarActor::SafeDownCast(prop)) {
        props.push_back(bar->GetLabelTextProperty());
        props.push_back(bar->GetTitleTextProperty());
      } else if (auto* axes = vtkCubeAxesActor::SafeDownCast(prop)) {
        for (int k = 0; k < 3; ++k) {
          props.push_back(axes->GetTitleTextProperty(k));
          props.push_back(axes->GetLabelTextProperty(k));
        }
      }
    }
  }
  return props;
}

// The window's colour buffer without its text (what GL2PS rasterizes).
ImageRgb8 CaptureWithoutText(vtkRenderWindow* window) {
  const std::vector<vtkTextProperty*> props = TextProperties(window);
  std::vector<double> opacity(props.size());
  for (size_t i = 0; i < props.size(); ++i) {
    opacity[i] = props[i]->GetOpacity();
    props[i]->SetOpacity(0.0);
  }
  const ImageRgb8 image = CaptureWindow(window);
  for (size_t i = 0; i < props.size(); ++i) props[i]->SetOpacity(opacity[i]);
  return image;
}

std::string Base64(const uint8_t* data, size_t size) {
  static const char kDigits[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (size_t i = 0; i < size; i += 3) {
    const uint32_t b0 = data[i];
    const uint32_t b1 = i + 1 < size ? data[i + 1] : 0;
    const uint32_t b2 = i + 2 < size ? data[i + 2] : 0;
    const uint32_t v = (b0 << 16) | (b1 << 8) | b2;
    out.push_back(kDigits[(v >> 18) & 63]);
    out.push_back(kDigits[(v >> 12) & 63]);
    out.push_back(i + 1 < size ? kDigits[(v >> 6) & 63] : '=');
    out.push_back(i + 2 < size ? kDigits[v & 63] : '=');
  }
  return out;
}

std::string EncodePng(const ImageRgb8& image) {
  auto writer = vtkSmartPointer<vtkPNGWriter>::New();
  writer->SetInputData(ToVtkImage(image));
  writer->WriteToMemoryOn();
  writer->Write();
  vtkUnsignedCharArray* bytes = writer->GetResult();
  REGNET_CHECK(bytes != nullptr && bytes->GetNumberOfValues() > 0)
      << "encoding a PNG in memory failed";
  return Base64(bytes->GetPointer(0),
                static_cast<size_t>(bytes->GetNumberOfValues()));
}

// GL2PS's SVG of a w x h window: the page set to (w, h) / pixels_per_point
// points and the raster of the window embedded under the vector content.
std::string CompleteGl2psSvg(std::string svg, const ImageRgb8& raster,
                             double pixels_per_point) {
  const int w = raster.width(), h = raster.height();
  char page[128];
  std::snprintf(page, sizeof(page), "width=\"%gpt\" height=\"%gpt\"",
                w / pixels_per_point, h / pixels_per_point);
  const std::string gl2ps_page = "width=\"" + std::to_string(w) +
                                 "pt\" height=\"" + std::to_string(h) + "pt\"";
  const size_t at = svg.find(gl2ps_page);
  REGNET_CHECK(at != std::string::npos)
      << "unexpected SVG from GL2PS (no page of " << w << "x" << h << ")";
  svg.replace(at, gl2ps_page.size(), page);
  const size_t group = svg.find("<g>");
  REGNET_CHECK(group != std::string::npos) << "unexpected SVG from GL2PS";
  const std::string image =
      "<g>\n<image x=\"0\" y=\"0\" width=\"" + std::to_string(w) +
      "\" height=\"" + std::to_string(h) +
      "\" preserveAspectRatio=\"none\" xlink:href=\"data:image/png;base64," +
      EncodePng(raster) + "\"/>\n";
  svg.replace(group, 4, image);
  return svg;
}

// GL2PS writes SVG text verbatim: escapes &, < and > inside <text>
// elements so the file is well-formed XML.
std::string EscapeSvgTexts(const std::string& svg) {
  std::string out;
  size_t at = 0;
  while (true) {
    const size_t open = svg.find("<text", at);
    const size_t body = open == std::string::npos ? open : svg.find('>', open);
    const size_t close =
        body == std::string::npos ? body : svg.find("</text>", body);
    if (close == std::string::npos) break;
    out.append(svg, at, body + 1 - at);
    for (size_t i = body + 1; i < close; ++i) {
      const char c = svg[i];
      out += c == '&'   ? "&amp;"
             : c == '<' ? "&lt;"
             : c == '>' ? "&gt;"
                        : std::string(1, c);
    }
    at = close;
  }
  out.append(svg, at, std::string::npos);
  return out;
}

// GL2PS's PDF sets the alpha of some paths with "/GS<n> gs" (a graphics
// state it never defines) and "<a> ca" (not an operator); viewers report
// syntax errors. Both are blanked in place, keeping every byte offset of the
// uncompressed file (its cross-reference table) valid.
void BlankUndefinedPdfStates(std::string* pdf) {
  auto blank = [&](size_t from, size_t to) {
    for (size_t i = from; i < to; ++i) (*pdf)[i] = ' ';
  };
  for (size_t at = pdf->find("\n/GS"); at != std::string::npos;
       at = pdf->find("\n/GS", at + 1)) {
    size_t end = at + 4;
    while (end < pdf->size() &&
           std::isdigit(static_cast<unsigned char>((*pdf)[end])))
      ++end;
    if (end > at + 4 && pdf->compare(end, 4, " gs\n") == 0)
      blank(at + 1, end + 3);
  }
  for (size_t at = pdf->find(" ca\n"); at != std::string::npos;
       at = pdf->find(" ca\n", at + 1)) {
    size_t start = at;
    while (start > 0 &&
           (std::isdigit(static_cast<unsigned char>((*pdf)[start - 1])) ||
            (*pdf)[start - 1] == '.'))
      --start;
    if (start < at && start > 0 && (*pdf)[start - 1] == '\n')
      blank(start, at + 3);
  }
}

void CreateParent(const std::string& path) {
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
}

// Runs vtkGL2PSExporter into `prefix`.pdf / .svg.
void ExportGl2ps(vtkRenderWindow* window, FigureFormat format,
                 const std::string& prefix) {
  auto exporter = vtkSmartPointer<vtkGL2PSExporter>::New();
  exporter->SetRenderWindow(window);
  if (format == FigureFormat::kPdf) {
    exporter->SetFileFormatToPDF();
  } else {
    exporter->SetFileFormatToSVG();
  }
  exporter->SetFilePrefix(prefix.c_str());
  exporter->CompressOff();
  exporter->SetTextAsPath(false);
  exporter->SetTitle("regnet figure");
  if (format == FigureFormat::kPdf) {
    exporter->Write();
    return;
  }
  // GL2PS prints on stderr that it cannot embed the raster in an SVG;
  // CompleteGl2psSvg embeds it.
  std::fflush(stderr);
  const int saved = dup(STDERR_FILENO);
  const int null = open("/dev/null", O_WRONLY);
  if (null >= 0) dup2(null, STDERR_FILENO);
  exporter->Write();
  std::fflush(stderr);
  if (saved >= 0) dup2(saved, STDERR_FILENO);
  for (int fd : {saved, null})
    if (fd >= 0) close(fd);
}

}  // namespace

void WriteWindow(vtkRenderWindow* window, FigureFormat format,
                 double pixels_per_point, const std::string& path) {
  if (format == FigureFormat::kPng) {
    WritePng(CaptureWindow(window), path);
    return;
  }
  CreateParent(path);
  AtomicOutput out(path);
  // GL2PS appends the extension to its file prefix.
  const std::string written = out.tmp_path() + "." + FigureFormatName(format);
  ImageRgb8 raster;
  if (format == FigureFormat::kSvg) raster = CaptureWithoutText(window);
  window->Render();
  ExportGl2ps(window, format, out.tmp_path());
  REGNET_CHECK(std::filesystem::exists(written))
      << path << ": the GL2PS export wrote nothing";
  if (format == FigureFormat::kSvg) {
    const std::string svg = ReadFile(written);
    std::filesystem::remove(written);
    WriteFileAtomic(
        path, EscapeSvgTexts(CompleteGl2psSvg(svg, raster, pixels_per_point)));
    return;
  }
  std::string pdf = ReadFile(written);
  std::filesystem::remove(written);
  BlankUndefinedPdfStates(&pdf);
  WriteFileAtomic(path, pdf);
}

void WriteFigureFiles(const FigureOutputOptions& output, int own_width,
                      int own_height, const WindowBuilder& build,
                      const std::string& path) {
  output.Check();
  for (const FigureFormat format : output.formats) {
    FigureOutputOptions o = output;
    // GL2PS makes the PDF page the window's size in points.
    if (format == FigureFormat::kPdf) o.dpi = 72.0;
    const FigureCanvas canvas = CanvasFor(o, own_width, own_height);
    vtkSmartPointer<vtkRenderWindow> window = build(canvas);
    const std::string file = FigurePath(path, format);
    WriteWindow(window, format, canvas.pixels_per_point, file);
  }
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
