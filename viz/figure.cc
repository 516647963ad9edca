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

// A font `by` points smaller than `size`, but not below 8 points unless
// `size` itself is (figures scaled down to a page).
int SmallerFont(int size, int by) {
  return std::max(std::min(8, size), size - by);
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

// Every panel's scalar image has one channel and every coloured panel a
// non-empty range.
void CheckPanels(const Figure& figure) {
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
}

// Where everything goes, in output pixels with a top-left origin: a title
// band, then rows of cells; a cell holds the panel title, the y-axis labels,
// the image, the colour bar and the x-axis labels.
struct FigureLayout {
  int margin = 0;
  int panel_width = 0;
  int columns = 0;
  int title_band = 0;     // height of the figure title's band
  int panel_title_h = 0;  // height of a panel title
  int bar_w = 0;          // width of a colour bar and its labels
  int axis_left = 0;      // width of the y-axis labels
  int axis_bottom = 0;    // height of the x-axis labels
  int cell_w = 0;
  std::vector<int> image_h;  // per panel: its scaled image's height
  std::vector<int> row_y;    // per row: its top
  int width = 0;
  int height = 0;
};

// The height of each panel's image scaled to the panel width (0 for empty
// cells).
std::vector<int> ScaledImageHeights(const std::vector<ImagePanel>& panels,
                                    int panel_width) {
  std::vector<int> image_h(panels.size(), 0);
  for (size_t i = 0; i < panels.size(); ++i) {
    if (!HasImage(panels[i])) continue;
    const int w = !panels[i].rgb.empty() ? panels[i].rgb.width()
                                         : panels[i].scalar.width();
    const int h = !panels[i].rgb.empty() ? panels[i].rgb.height()
                                         : panels[i].scalar.height();
    REGNET_CHECK(w > 0 && h > 0)
        << "figure panel " << i << " has an empty image";
    image_h[i] =
        std::max(1, static_cast<int>(std::lround(double(panel_width) * h / w)));
  }
  return image_h;
}

FigureLayout ComputeLayout(const Figure& figure, const FigureOptions& options) {
  const auto& panels = figure.panels;
  FigureLayout l;
  l.margin = options.margin;
  l.panel_width = options.panel_width;
  l.columns = std::min<int>(options.columns, static_cast<int>(panels.size()));
  const int rows =
      static_cast<int>((panels.size() + l.columns - 1) / l.columns);
  bool any_bar = false, any_axes = false, any_title = false;
  for (const auto& p : panels) {
    any_bar |= p.color_bar && HasImage(p);
    any_axes |= HasAxes(p) && HasImage(p);
    any_title |= !p.title.empty();
  }
  const int ptf = options.panel_title_font_size;
  l.title_band = figure.title.empty() ? 0 : options.title_font_size * 2;
  l.panel_title_h = any_title ? static_cast<int>(ptf * 1.8) : 0;
  l.bar_w = any_bar ? options.color_bar_width : 0;
  l.axis_left = any_axes ? static_cast<int>(ptf * 2.6) : 0;
  l.axis_bottom = any_axes ? static_cast<int>(ptf * 2.6) : 0;
  l.cell_w = l.axis_left + l.panel_width + l.bar_w;

  l.image_h = ScaledImageHeights(panels, l.panel_width);
  std::vector<int> row_h(rows, 0);
  for (size_t i = 0; i < panels.size(); ++i) {
    row_h[i / l.columns] = std::max(row_h[i / l.columns], l.image_h[i]);
  }
  l.row_y.assign(rows, 0);
  int y = l.margin + l.title_band;
  for (int r = 0; r < rows; ++r) {
    l.row_y[r] = y;
    y += l.panel_title_h + std::max(row_h[r], 1) + l.axis_bottom + l.margin;
  }
  l.width = l.margin + l.columns * (l.cell_w + l.margin);
  l.height = y;
  return l;
}

// Adds the figure's actors to a renderer at the places of a layout. Display
// coordinates have their origin at the bottom left: Flip converts a layout y.
struct FigureDrawer {
  const FigureOptions& options;
  const FigureLayout& layout;
  vtkRenderer* renderer;

  double Flip(double top_y) const { return layout.height - top_y; }

  void Title(const std::string& title) const {
    renderer->AddActor2D(MakeText(title, layout.width / 2.0,
                                  Flip(layout.margin + layout.title_band / 2.0),
                                  options.title_font_size, options.text_color,
                                  0, 0));
  }

  // Panel i's title, image, overlay, axes and colour bar; fills where its
  // image and colour bar went and returns the bar (null when it has none).
  vtkSmartPointer<vtkScalarBarActor> Panel(const ImagePanel& p, size_t i,
                                           PixelRect* image_rect,
                                           PixelRect* bar_rect) const {
    const int col = static_cast<int>(i) % layout.columns;
    const int row = static_cast<int>(i) / layout.columns;
    const int cell_x = layout.margin + col * (layout.cell_w + layout.margin);
    const int img_x = cell_x + layout.axis_left;
    const int img_y = layout.row_y[row] + layout.panel_title_h;
    const int pw = layout.panel_width;
    if (!p.title.empty()) {
      renderer->AddActor2D(
          MakeText(p.title, img_x + pw / 2.0,
                   Flip(layout.row_y[row] + layout.panel_title_h / 2.0),
                   options.panel_title_font_size, options.text_color, 0, 0));
    }
    if (!HasImage(p)) return nullptr;
    const PixelRect rect{img_x, img_y, pw, layout.image_h[i]};
    *image_rect = rect;
    const ImageRgb8 source = PanelRgb(p, i);
    Image(ResizeImage(source, rect.width, rect.height, p.nearest), rect);
    if (!p.overlay.empty()) Overlay(p, source, rect);
    if (HasAxes(p)) Axes(p, rect);
    if (!p.color_bar) return nullptr;
    *bar_rect = {img_x + pw + 6, img_y, layout.bar_w - 8, rect.height};
    return ColorBar(p, *bar_rect);
  }

  void Image(const ImageRgb8& scaled, const PixelRect& rect) const {
    auto mapper = vtkSmartPointer<vtkImageMapper>::New();
    mapper->SetInputData(internal::ToVtkImage(scaled));
    mapper->SetColorWindow(255.0);
    mapper->SetColorLevel(127.5);
    auto actor = vtkSmartPointer<vtkActor2D>::New();
    actor->SetMapper(mapper);
    actor->SetPosition(rect.x, Flip(rect.y + rect.height));
    renderer->AddActor2D(actor);
  }

  // The panel's segments, scaled from the source image to the rectangle.
  void Overlay(const ImagePanel& p, const ImageRgb8& source,
               const PixelRect& rect) const {
    const double sx = static_cast<double>(rect.width) / source.width();
    const double sy = static_cast<double>(rect.height) / source.height();
    auto points = vtkSmartPointer<vtkPoints>::New();
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    for (const OverlayLine& l : p.overlay) {
      const vtkIdType a = points->InsertNextPoint(
          rect.x + l.x0 * sx, Flip(rect.y + l.y0 * sy), 0.0);
      const vtkIdType b = points->InsertNextPoint(
          rect.x + l.x1 * sx, Flip(rect.y + l.y1 * sy), 0.0);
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
    line_actor->GetProperty()->SetLineWidth(
        static_cast<float>(options.overlay_line_width));
    renderer->AddActor2D(line_actor);
  }

  // The value range at the image's edges and the axis labels.
  void Axes(const ImagePanel& p, const PixelRect& rect) const {
    const int fs = SmallerFont(options.panel_title_font_size, 2);
    const Rgb8& tc = options.text_color;
    const int x = rect.x, y = rect.y, w = rect.width, h = rect.height;
    const double below = Flip(y + h + 3);
    renderer->AddActor2D(
        MakeText(FormatNumber(p.x_min), x, below, fs, tc, -1, 1));
    renderer->AddActor2D(
        MakeText(FormatNumber(p.x_max), x + w, below, fs, tc, 1, 1));
    renderer->AddActor2D(MakeText(p.x_label, x + w / 2.0, below, fs, tc, 0, 1));
    renderer->AddActor2D(
        MakeText(FormatNumber(p.y_max), x - 3, Flip(y), fs, tc, 1, 1));
    renderer->AddActor2D(
        MakeText(FormatNumber(p.y_min), x - 3, Flip(y + h), fs, tc, 1, -1));
    renderer->AddActor2D(
        MakeText(p.y_label, x - 3, Flip(y + h / 2.0), fs, tc, 0, -1, 90.0));
  }

  vtkSmartPointer<vtkScalarBarActor> ColorBar(const ImagePanel& p,
                                              const PixelRect& rect) const {
    const int ptf = options.panel_title_font_size;
    auto bar = vtkSmartPointer<vtkScalarBarActor>::New();
    bar->SetLookupTable(internal::MakeLookupTable(p.color_map, p.min, p.max));
    bar->SetOrientationToVertical();
    bar->SetNumberOfLabels(5);
    bar->SetLabelFormat("%.3g");
    bar->SetTitle(p.color_bar_title.c_str());
    bar->UnconstrainedFontSizeOn();
    bar->SetBarRatio(0.3);
    bar->SetTextPositionToSucceedScalarBar();
    SetTextStyle(bar->GetLabelTextProperty(), SmallerFont(ptf, 3),
                 options.text_color);
    SetTextStyle(bar->GetTitleTextProperty(), SmallerFont(ptf, 2),
                 options.text_color);
    const double width = layout.width, height = layout.height;
    bar->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
    bar->SetPosition(rect.x / width, Flip(rect.y + rect.height) / height);
    bar->SetPosition2(rect.width / width, rect.height / height);
    renderer->AddActor2D(bar);
    return bar;
  }
};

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
  REGNET_CHECK(overlay_line_width > 0.0)
      << "figure overlay line width must be > 0";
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

namespace {

// The figure's window; fills result's rectangles and colour bars.
vtkSmartPointer<vtkRenderWindow> BuildFigure(
    const Figure& figure, const FigureOptions& options, FigureRender* result,
    std::vector<vtkSmartPointer<vtkScalarBarActor>>* bars) {
  options.Check();
  CheckPanels(figure);
  const FigureLayout layout = ComputeLayout(figure, options);
  auto window = internal::MakeOffscreenWindow(layout.width, layout.height,
                                              "rendering a figure");
  auto renderer = vtkSmartPointer<vtkRenderer>::New();
  const Rgb8& bg = options.background;
  renderer->SetBackground(bg[0] / 255.0, bg[1] / 255.0, bg[2] / 255.0);
  window->AddRenderer(renderer);
  const FigureDrawer draw{options, layout, renderer};
  if (!figure.title.empty()) draw.Title(figure.title);

  const auto& panels = figure.panels;
  result->image_rects.resize(panels.size());
  result->color_bar_rects.resize(panels.size());
  bars->assign(panels.size(), nullptr);
  for (size_t i = 0; i < panels.size(); ++i) {
    (*bars)[i] = draw.Panel(panels[i], i, &result->image_rects[i],
                            &result->color_bar_rects[i]);
  }
  return window;
}

int Scaled(int points, double scale) {
  return static_cast<int>(std::lround(points * scale));
}

// The options for a canvas: every size of `o` (fonts, margins, panels, lines)
// times one factor, pixels_per_point without a physical size, else the one
// that makes the figure fill the canvas's width (and fit its height when
// `fit_height`). The rigid grid cannot reflow, so text scales with it.
FigureOptions OptionsForCanvas(const Figure& figure, FigureOptions o,
                               const FigureCanvas& canvas, bool sized,
                               bool fit_height) {
  double k = canvas.pixels_per_point;
  if (sized) {
    const FigureLayout own = ComputeLayout(figure, o);
    k = static_cast<double>(canvas.width) / own.width;
    if (fit_height)
      k = std::min(k, static_cast<double>(canvas.height) / own.height);
  }
  o.title_font_size = std::max(4, Scaled(o.title_font_size, k));
  o.panel_title_font_size = std::max(4, Scaled(o.panel_title_font_size, k));
  o.color_bar_width = std::max(20, Scaled(o.color_bar_width, k));
  o.margin = Scaled(o.margin, k);
  o.overlay_line_width *= k;
  o.panel_width = std::clamp(Scaled(o.panel_width, k), 16, 4096);
  return o;
}

}  // namespace

FigureRender RenderFigure(const Figure& figure, const FigureOptions& options) {
  FigureRender result;
  std::vector<vtkSmartPointer<vtkScalarBarActor>> bars;
  auto window = BuildFigure(figure, options, &result, &bars);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  result.color_bar_ranges.assign(figure.panels.size(), {nan, nan});
  result.image = internal::CaptureWindow(window);
  for (size_t i = 0; i < bars.size(); ++i) {
    if (!bars[i]) continue;
    const double* range = bars[i]->GetLookupTable()->GetRange();
    result.color_bar_ranges[i] = {range[0], range[1]};
  }
  return result;
}

void WriteFigure(const Figure& figure, const FigureOptions& options,
                 const FigureOutputOptions& output, const std::string& path) {
  options.Check();
  CheckPanels(figure);
  const FigureLayout own = ComputeLayout(figure, options);
  const bool sized = output.size.width_cm > 0.0;
  const bool fit_height = output.size.height_cm > 0.0;
  internal::WriteFigureFiles(
      output, own.width, own.height,
      [&](const FigureCanvas& canvas) {
        FigureRender unused;
        std::vector<vtkSmartPointer<vtkScalarBarActor>> bars;
        return BuildFigure(
            figure,
            OptionsForCanvas(figure, options, canvas, sized, fit_height),
            &unused, &bars);
      },
      path);
}

void WriteFigurePng(const Figure& figure, const FigureOptions& options,
                    const std::string& png_path) {
  WritePng(RenderFigure(figure, options).image, png_path);
}

}  // namespace regnet
