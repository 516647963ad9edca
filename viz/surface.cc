#include "viz/surface.h"

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCubeAxesActor.h>
#include <vtkDoubleArray.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkWarpScalar.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/check.h"
#include "viz/vtk_render.h"

namespace regnet {

void SurfaceSpec::Check() const {
  REGNET_CHECK(nx >= 2 && ny >= 2)
      << "a surface needs a grid of at least 2x2, got " << nx << "x" << ny;
  REGNET_CHECK(values.size() == static_cast<size_t>(nx) * ny)
      << "surface '" << title << "': " << values.size() << " values for a "
      << nx << "x" << ny << " grid";
  REGNET_CHECK(x_max > x_min && y_max > y_min)
      << "surface '" << title << "': empty axis range";
  REGNET_CHECK(height_scale > 0.0) << "surface height scale must be > 0";
  REGNET_CHECK(width >= 64 && height >= 64) << "surface size must be >= 64x64";
}

namespace {

// The surface's window and what tests read back.
struct SurfaceScene {
  vtkSmartPointer<vtkRenderWindow> window;
  vtkSmartPointer<vtkPolyDataMapper> mapper;
  int num_cells = 0;
};

// The surface on a width x height canvas, text sizes times `scale`.
SurfaceScene BuildSurface(const SurfaceSpec& spec, int width, int height,
                          double scale) {
  double vmin = std::numeric_limits<double>::infinity(), vmax = -vmin;
  for (double v : spec.values) {
    if (!std::isfinite(v)) continue;
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
  }
  REGNET_CHECK(std::isfinite(vmin))
      << "surface '" << spec.title << "' has no finite value";
  if (!(vmax > vmin)) vmax = vmin + 1e-9 + std::fabs(vmin) * 1e-6;

  // Grid on [-1, 1] x [-a, a] (aspect 1), heights added by vtkWarpScalar.
  auto points = vtkSmartPointer<vtkPoints>::New();
  auto scalars = vtkSmartPointer<vtkDoubleArray>::New();
  scalars->SetName("value");
  for (int j = 0; j < spec.ny; ++j) {
    for (int i = 0; i < spec.nx; ++i) {
      const double v = spec.values[i + spec.nx * j];
      points->InsertNextPoint(-1.0 + 2.0 * i / (spec.nx - 1),
                              -1.0 + 2.0 * j / (spec.ny - 1), 0.0);
      scalars->InsertNextValue(std::isfinite(v) ? v : vmin);
    }
  }
  auto quads = vtkSmartPointer<vtkCellArray>::New();
  int num_cells = 0;
  for (int j = 0; j + 1 < spec.ny; ++j) {
    for (int i = 0; i + 1 < spec.nx; ++i) {
      const vtkIdType ids[4] = {i + spec.nx * j, i + 1 + spec.nx * j,
                                i + 1 + spec.nx * (j + 1),
                                i + spec.nx * (j + 1)};
      bool finite = true;
      for (vtkIdType id : ids) finite &= std::isfinite(spec.values[id]);
      if (!finite) continue;
      quads->InsertNextCell(4, ids);
      ++num_cells;
    }
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(quads);
  poly->GetPointData()->SetScalars(scalars);

  auto warp = vtkSmartPointer<vtkWarpScalar>::New();
  warp->SetInputData(poly);
  warp->UseNormalOn();
  warp->SetNormal(0.0, 0.0, 1.0);
  warp->SetScaleFactor(2.0 * spec.height_scale / (vmax - vmin));
  warp->Update();
  // Shift so the lowest point sits at z = 0.
  vtkPolyData* warped = warp->GetPolyDataOutput();
  const double z0 = vmin * 2.0 * spec.height_scale / (vmax - vmin);
  for (vtkIdType k = 0; k < warped->GetNumberOfPoints(); ++k) {
    double p[3];
    warped->GetPoint(k, p);
    warped->GetPoints()->SetPoint(k, p[0], p[1], p[2] - z0);
  }

  auto lut = internal::MakeLookupTable(spec.color_map, vmin, vmax);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(warped);
  mapper->SetLookupTable(lut);
  mapper->SetScalarRange(vmin, vmax);
  mapper->ScalarVisibilityOn();
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);

  auto window =
      internal::MakeOffscreenWindow(width, height, "rendering a surface");
  auto renderer = vtkSmartPointer<vtkRenderer>::New();
  renderer->SetBackground(1.0, 1.0, 1.0);
  renderer->AddActor(actor);
  window->AddRenderer(renderer);

  auto axes = vtkSmartPointer<vtkCubeAxesActor>::New();
  axes->SetBounds(-1.0, 1.0, -1.0, 1.0, 0.0, 2.0 * spec.height_scale);
  axes->SetXAxisRange(spec.x_min, spec.x_max);
  axes->SetYAxisRange(spec.y_min, spec.y_max);
  axes->SetZAxisRange(vmin, vmax);
  axes->SetXTitle(spec.x_label.c_str());
  axes->SetYTitle(spec.y_label.c_str());
  axes->SetZTitle(spec.value_label.c_str());
  axes->SetCamera(renderer->GetActiveCamera());
  axes->SetFlyModeToOuterEdges();
  if (scale != 1.0) axes->SetScreenSize(axes->GetScreenSize() * scale);
  for (int k = 0; k < 3; ++k) {
    axes->GetTitleTextProperty(k)->SetColor(0, 0, 0);
    axes->GetLabelTextProperty(k)->SetColor(0, 0, 0);
  }
  axes->GetXAxesLinesProperty()->SetColor(0.2, 0.2, 0.2);
  axes->GetYAxesLinesProperty()->SetColor(0.2, 0.2, 0.2);
  axes->GetZAxesLinesProperty()->SetColor(0.2, 0.2, 0.2);
  renderer->AddActor(axes);

  auto bar = vtkSmartPointer<vtkScalarBarActor>::New();
  bar->SetLookupTable(lut);
  bar->SetTitle(spec.value_label.c_str());
  bar->SetNumberOfLabels(5);
  bar->SetLabelFormat("%.3g");
  bar->GetLabelTextProperty()->SetColor(0, 0, 0);
  bar->GetTitleTextProperty()->SetColor(0, 0, 0);
  bar->SetPosition(0.88, 0.1);
  bar->SetPosition2(0.11, 0.8);
  renderer->AddActor2D(bar);

  if (!spec.title.empty()) {
    auto text = vtkSmartPointer<vtkTextActor>::New();
    text->SetInput(spec.title.c_str());
    text->GetTextProperty()->SetFontSize(
        static_cast<int>(std::lround(16 * scale)));
    text->GetTextProperty()->SetColor(0, 0, 0);
    text->GetTextProperty()->SetJustificationToCentered();
    text->GetTextProperty()->SetVerticalJustificationToTop();
    text->SetDisplayPosition(width / 2,
                             height - static_cast<int>(std::lround(6 * scale)));
    renderer->AddActor2D(text);
  }

  // Looking at the centre from the -y side, elevation above the xy plane, then
  // orbited about the vertical axis; z is up.
  vtkCamera* camera = renderer->GetActiveCamera();
  const double e = spec.elevation_deg * M_PI / 180.0;
  camera->SetFocalPoint(0.0, 0.0, spec.height_scale);
  camera->SetPosition(0.0, -5.0 * std::cos(e),
                      spec.height_scale + 5.0 * std::sin(e));
  camera->SetViewUp(0.0, 0.0, 1.0);
  camera->Azimuth(spec.azimuth_deg);
  camera->OrthogonalizeViewUp();
  renderer->ResetCamera();
  camera->Zoom(1.1);
  renderer->ResetCameraClippingRange();

  return {window, mapper, num_cells};
}

}  // namespace

SurfaceRender RenderSurface(const SurfaceSpec& spec) {
  spec.Check();
  const SurfaceScene scene = BuildSurface(spec, spec.width, spec.height, 1.0);
  SurfaceRender result;
  result.image = internal::CaptureWindow(scene.window);
  const double* range = scene.mapper->GetScalarRange();
  result.value_range = {range[0], range[1]};
  result.num_cells = scene.num_cells;
  return result;
}

void WriteSurface(const SurfaceSpec& spec, const FigureOutputOptions& output,
                  const std::string& path) {
  spec.Check();
  internal::WriteFigureFiles(
      output, spec.width, spec.height,
      [&](const FigureCanvas& canvas) {
        return BuildSurface(spec, canvas.width, canvas.height,
                            canvas.pixels_per_point)
            .window;
      },
      path);
}

}  // namespace regnet
