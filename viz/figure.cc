#include "viz/figure.h"

#include <vtkActor2D.h>
#include <vtkCellArray.h>
#include <vtkImageMapper.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper2D.h>
#include <vtkProperty2D.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/util/check.h"
#include "viz/png.h"
#include "viz/vtk_render.h"

namespace regnet {
namespace {

bool HasImage(const ImagePanel& p) {
  return !p.rgb.empty() || !p.scalar.empty();
}
bool HasAxes(const ImagePanel& p) {
  return !p.x_label.empty() || !p.y_label.empty();
}

std::string FormatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", v);
  return buf;
}

// The panel's image in RGB at its stored size.
ImageRgb8 PanelRgb(const ImagePanel& p, size_t index) {
  if (!p.rgb.empty()) {
    REGNET_CHECK(p.rgb.channels() == 3)
        << "figure panel " << index << " ('" << p.title << "'): RGB image has "
        << p.rgb.channels() << " channels, expected 3";
    return p.rgb;
  }
  return ApplyColorMap(p.scalar, p.min, p.max, p.color_map);
}

void SetTextStyle(vtkTextProperty* prop, int size, const Rgb8& color) {
  prop->SetFontSize(size);
  prop->SetColor(color[0] / 255.0, color[1] / 255.0, color[2] / 255.0);
  prop->SetFontFamilyToArial();
  prop->BoldOff();
  prop->ItalicOff();
  prop->ShadowOff();
}

// A text actor at display position (x, y) (VTK's bottom-left origin).
vtkSmartPointer<vtkTextActor> MakeText(const std::string& text, double x,
                                       double y, int size, const Rgb8& color,
                                       int hjust, int vjust,
                                       double orientation = 0.0) {
  auto actor = vtkSmartPointer<vtkTextActor>::New();
  actor->SetInput(text.c_str());
  vtkTextProperty* prop = actor->GetTextProperty();
  SetTextStyle(prop, size, color);
  if (hjust < 0) prop->SetJustificationToLeft();
  if (hjust == 0) prop->SetJustificationToCentered();
  if (hjust > 0) prop->SetJustificationToRight();
  if (vjust < 0) prop->SetVerticalJustificationToBottom();
  if (vjust == 0) prop->SetVerticalJustificationToCentered();
  if (vjust > 0) prop->SetVerticalJustificationToTop();
  prop->SetOrientation(orientation);
  actor->SetDisplayPosition(static_cast<int>(std::lround(x)),
                            static_cast<int>(std::lround(y)));
  return actor;
}

}  // namespace

ImagePanel ImagePanel::Rgb(std::string title, ImageRgb8 image) {
  ImagePanel p;
  p.title = std::move(title);
  p.rgb = std::move(image);
  return p;
}

ImagePanel ImagePanel::Scalar(std::string title, ImageF values, ColorMap map,
                              double min, double max,
                              std::string color_bar_title) {
  ImagePanel p;
  p.title = std::move(title);
  p.scalar = std::move(values);
  p.color_map = map;
  p.min = min;
  p.max = max;
  p.color_bar = true;
  p.color_bar_title = std::move(color_bar_title);
  return p;
}

void FigureOptions::Check() const {
  REGNET_CHECK(columns >= 1) << "figure columns must be >= 1, got " << columns;
  REGNET_CHECK(panel_width >= 16 && panel_width <= 4096)
      << "figure panel width must be in [16, 4096], got " << panel_width;
  REGNET_CHECK(title_font_size >= 4 && panel_title_font_size >= 4)
      << "figure font sizes must be >= 4";
  REGNET_CHECK(color_bar_width >= 20) << "colour bar width must be >= 20";
  REGNET_CHECK(margin >= 0) << "figure margin must be >= 0";
}

ImageRgb8 ResizeImage(const ImageRgb8& image, int width, int height,
                      bool nearest) {
  REGNET_CHECK(!image.empty() && width > 0 && height > 0)
      << "cannot resize a " << image.width() << "x" << image.height()
      << " image to " << width << "x" << height;
  const int nc = image.channels();
  ImageRgb8 out(width, height, nc);
  const double sx = static_cast<double>(image.width()) / width;
  const double sy = static_cast<double>(image.height()) / height;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      // Output pixel centre in input pixel positions (centre convention).
      const double u = (x + 0.5) * sx - 0.5;
      const double v = (y + 0.5) * sy - 0.5;
      if (nearest) {
        const int xi = std::clamp(static_cast<int>(std::floor(u + 0.5)), 0,
                                  image.width() - 1);
        const int yi = std::clamp(static_cast<int>(std::floor(v + 0.5)), 0,
                                  image.height() - 1);
        for (int c = 0; c < nc; ++c) out.at(x, y, c) = image.at(xi, yi, c);
        continue;
      }
      const double uc = std::clamp(u, 0.0, image.width() - 1.0);
      const double vc = std::clamp(v, 0.0, image.height() - 1.0);
      const int x0 = static_cast<int>(uc), y0 = static_cast<int>(vc);
      const int x1 = std::min(x0 + 1, image.width() - 1);
      const int y1 = std::min(y0 + 1, image.height() - 1);
      const double fx = uc - x0, fy = vc - y0;
      for (int c = 0; c < nc; ++c) {
        const double top =
            (1 - fx) * image.at(x0, y0, c) + fx * image.at(x1, y0, c);
        const double bot =
            (1 - fx) * image.at(x0, y1, c) + fx * image.at(x1, y1, c);
        out.at(x, y, c) = static_cast<uint8_t>(
            std::lround(std::clamp((1 - fy) * top + fy * bot, 0.0, 255.0)));
      }
    }
  }
  return out;
}

FigureRender RenderFigure(const Figure& figure, const FigureOptions& options) {
  options.Check();
  const auto& panels = figure.panels;
  REGNET_CHECK(!panels.empty())
      << "figure '" << figure.title << "' has no panels";
  for (size_t i = 0; i < panels.size(); ++i) {
    const ImagePanel& p = panels[i];
    if (p.rgb.empty() && !p.scalar.empty()) {
      REGNET_CHECK(p.scalar.channels() == 1)
          << "figure panel " << i << " ('" << p.title << "'): scalar image has "
          << p.scalar.channels() << " channels, expected 1";
    }
    if (HasImage(p) && (p.color_bar || p.rgb.empty())) {
      REGNET_CHECK(p.max > p.min)
          << "figure panel " << i << " ('" << p.title << "'): colour range ["
          << p.min << ", " << p.max << "] is empty";
    }
  }

  // Layout, top-left origin.
  const int m = options.margin;
  const int pw = options.panel_width;
  const int cols =
      std::min<int>(options.columns, static_cast<int>(panels.size()));
  const int rows = static_cast<int>((panels.size() + cols - 1) / cols);
  bool any_bar = false, any_axes = false, any_title = false;
  for (const auto& p : panels) {
    any_bar |= p.color_bar && HasImage(p);
    any_axes |= HasAxes(p) && HasImage(p);
    any_title |= !p.title.empty();
  }
  const int ptf = options.panel_title_font_size;
  const int title_band = figure.title.empty() ? 0 : options.title_font_size * 2;
  const int ptitle_h = any_title ? static_cast<int>(ptf * 1.8) : 0;
  const int bar_w = any_bar ? options.color_bar_width : 0;
  const int axis_left = any_axes ? static_cast<int>(ptf * 2.6) : 0;
  const int axis_bottom = any_axes ? static_cast<int>(ptf * 2.6) : 0;
  const int cell_w = axis_left + pw + bar_w;

  std::vector<int> image_h(panels.size(), 0);
  std::vector<int> row_h(rows, 0);
  for (size_t i = 0; i < panels.size(); ++i) {
    if (!HasImage(panels[i])) continue;
    const int w = !panels[i].rgb.empty() ? panels[i].rgb.width()
                                         : panels[i].scalar.width();
    const int h = !panels[i].rgb.empty() ? panels[i].rgb.height()
                                         : panels[i].scalar.height();
    REGNET_CHECK(w > 0 && h > 0)
        << "figure panel " << i << " has an empty image";
    image_h[i] = std::max(1, static_cast<int>(std::lround(double(pw) * h / w)));
    row_h[i / cols] = std::max(row_h[i / cols], image_h[i]);
  }
  std::vector<int> row_y(rows, 0);
  int y = m + title_band;
  for (int r = 0; r < rows; ++r) {
    row_y[r] = y;
    y += ptitle_h + std::max(row_h[r], 1) + axis_bottom + m;
  }
  const int width = m + cols * (cell_w + m);
  const int height = y;

  auto window =
      internal::MakeOffscreenWindow(width, height, "rendering a figure");
  auto renderer = vtkSmartPointer<vtkRenderer>::New();
  const Rgb8& bg = options.background;
  renderer->SetBackground(bg[0] / 255.0, bg[1] / 255.0, bg[2] / 255.0);
  window->AddRenderer(renderer);
  const Rgb8& tc = options.text_color;
  // Display coordinates have their origin at the bottom left.
  auto flip = [&](double top_y) { return height - top_y; };

  if (!figure.title.empty()) {
    renderer->AddActor2D(MakeText(figure.title, width / 2.0,
                                  flip(m + title_band / 2.0),
                                  options.title_font_size, tc, 0, 0));
  }

  FigureRender result;
  result.image_rects.resize(panels.size());
  result.color_bar_rects.resize(panels.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  result.color_bar_ranges.assign(panels.size(), {nan, nan});
  std::vector<vtkSmartPointer<vtkScalarBarActor>> bars(panels.size());

  for (size_t i = 0; i < panels.size(); ++i) {
    const ImagePanel& p = panels[i];
    const int col = static_cast<int>(i) % cols;
    const int row = static_cast<int>(i) / cols;
    const int cell_x = m + col * (cell_w + m);
    const int img_x = cell_x + axis_left;
    const int img_y = row_y[row] + ptitle_h;
    if (!p.title.empty()) {
      renderer->AddActor2D(MakeText(p.title, img_x + pw / 2.0,
                                    flip(row_y[row] + ptitle_h / 2.0), ptf, tc,
                                    0, 0));
    }
    if (!HasImage(p)) continue;
    const int ih = image_h[i];
    const ImageRgb8 source = PanelRgb(p, i);
    const ImageRgb8 scaled = ResizeImage(source, pw, ih, p.nearest);
    result.image_rects[i] = {img_x, img_y, pw, ih};

    auto mapper = vtkSmartPointer<vtkImageMapper>::New();
    mapper->SetInputData(internal::ToVtkImage(scaled));
    mapper->SetColorWindow(255.0);
    mapper->SetColorLevel(127.5);
    auto actor = vtkSmartPointer<vtkActor2D>::New();
    actor->SetMapper(mapper);
    actor->SetPosition(img_x, flip(img_y + ih));
    renderer->AddActor2D(actor);

    if (!p.overlay.empty()) {
      const double sx = static_cast<double>(pw) / source.width();
      const double sy = static_cast<double>(ih) / source.height();
      auto points = vtkSmartPointer<vtkPoints>::New();
      auto lines = vtkSmartPointer<vtkCellArray>::New();
      for (const OverlayLine& l : p.overlay) {
        const vtkIdType a = points->InsertNextPoint(
            img_x + l.x0 * sx, flip(img_y + l.y0 * sy), 0.0);
        const vtkIdType b = points->InsertNextPoint(
            img_x + l.x1 * sx, flip(img_y + l.y1 * sy), 0.0);
        const vtkIdType ids[2] = {a, b};
        lines->InsertNextCell(2, ids);
      }
      auto poly = vtkSmartPointer<vtkPolyData>::New();
      poly->SetPoints(points);
      poly->SetLines(lines);
      auto line_mapper = vtkSmartPointer<vtkPolyDataMapper2D>::New();
      line_mapper->SetInputData(poly);
      auto line_actor = vtkSmartPointer<vtkActor2D>::New();
      line_actor->SetMapper(line_mapper);
      const Rgb8& oc = p.overlay_color;
      line_actor->GetProperty()->SetColor(oc[0] / 255.0, oc[1] / 255.0,
                                          oc[2] / 255.0);
      line_actor->GetProperty()->SetLineWidth(1.5);
      renderer->AddActor2D(line_actor);
    }

    if (HasAxes(p)) {
      const int fs = std::max(8, ptf - 2);
      const double below = flip(img_y + ih + 3);
      renderer->AddActor2D(
          MakeText(FormatNumber(p.x_min), img_x, below, fs, tc, -1, 1));
      renderer->AddActor2D(
          MakeText(FormatNumber(p.x_max), img_x + pw, below, fs, tc, 1, 1));
      renderer->AddActor2D(
          MakeText(p.x_label, img_x + pw / 2.0, below, fs, tc, 0, 1));
      renderer->AddActor2D(MakeText(FormatNumber(p.y_max), img_x - 3,
                                    flip(img_y), fs, tc, 1, 1));
      renderer->AddActor2D(MakeText(FormatNumber(p.y_min), img_x - 3,
                                    flip(img_y + ih), fs, tc, 1, -1));
      renderer->AddActor2D(MakeText(
          p.y_label, img_x - 3, flip(img_y + ih / 2.0), fs, tc, 0, -1, 90.0));
    }

    if (p.color_bar) {
      const PixelRect rect{img_x + pw + 6, img_y, bar_w - 8, ih};
      result.color_bar_rects[i] = rect;
      auto bar = vtkSmartPointer<vtkScalarBarActor>::New();
      bar->SetLookupTable(internal::MakeLookupTable(p.color_map, p.min, p.max));
      bar->SetOrientationToVertical();
      bar->SetNumberOfLabels(5);
      bar->SetLabelFormat("%.3g");
      bar->SetTitle(p.color_bar_title.c_str());
      bar->UnconstrainedFontSizeOn();
      bar->SetBarRatio(0.3);
      bar->SetTextPositionToSucceedScalarBar();
      SetTextStyle(bar->GetLabelTextProperty(), std::max(8, ptf - 3), tc);
      SetTextStyle(bar->GetTitleTextProperty(), std::max(8, ptf - 2), tc);
      bar->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
      bar->SetPosition(
          static_cast<double>(rect.x) / width,
          static_cast<double>(flip(rect.y + rect.height)) / height);
      bar->SetPosition2(static_cast<double>(rect.width) / width,
                        static_cast<double>(rect.height) / height);
      renderer->AddActor2D(bar);
      bars[i] = bar;
    }
  }

  result.image = internal::CaptureWindow(window);
  for (size_t i = 0; i < panels.size(); ++i) {
    if (!bars[i]) continue;
    const double* range = bars[i]->GetLookupTable()->GetRange();
    result.color_bar_ranges[i] = {range[0], range[1]};
  }
  return result;
}

void WriteFigurePng(const Figure& figure, const FigureOptions& options,
                    const std::string& png_path) {
  WritePng(RenderFigure(figure, options).image, png_path);
}

}  // namespace regnet
