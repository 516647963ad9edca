#include "viz/point_cloud.h"

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/util/check.h"
#include "core/util/file_util.h"
#include "viz/display.h"
#include "viz/vtk_render.h"

namespace regnet {
namespace {

vtkSmartPointer<vtkPolyData> ToPolyData(const PointCloud& cloud) {
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(static_cast<vtkIdType>(cloud.size()));
  auto colors = vtkSmartPointer<vtkUnsignedCharArray>::New();
  colors->SetName("colors");
  colors->SetNumberOfComponents(3);
  colors->SetNumberOfTuples(static_cast<vtkIdType>(cloud.size()));
  auto verts = vtkSmartPointer<vtkCellArray>::New();
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    points->SetPoint(static_cast<vtkIdType>(i), p.x(), p.y(), p.z());
    for (int c = 0; c < 3; ++c) {
      colors->SetValue(static_cast<vtkIdType>(3 * i + c), cloud.colors[i][c]);
    }
    const vtkIdType id = static_cast<vtkIdType>(i);
    verts->InsertNextCell(1, &id);
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetVerts(verts);
  poly->GetPointData()->SetScalars(colors);
  return poly;
}

// The frusta as one poly data of lines coloured per frustum.
vtkSmartPointer<vtkActor> FrustaActor(const std::vector<CameraFrustum>& frusta,
                                      double line_width) {
  auto points = vtkSmartPointer<vtkPoints>::New();
  auto lines = vtkSmartPointer<vtkCellArray>::New();
  auto colors = vtkSmartPointer<vtkUnsignedCharArray>::New();
  colors->SetNumberOfComponents(3);
  for (const CameraFrustum& f : frusta) {
    const Eigen::Vector3d centre = f.out_from_cam.translation;
    const vtkIdType c =
        points->InsertNextPoint(centre.x(), centre.y(), centre.z());
    vtkIdType corner[4];
    const double w = f.image_width, h = f.image_height;
    const Eigen::Vector2d uv[4] = {{0, 0}, {w, 0}, {w, h}, {0, h}};
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d p =
          f.out_from_cam * f.camera.Unproject(uv[k], f.depth);
      corner[k] = points->InsertNextPoint(p.x(), p.y(), p.z());
    }
    for (int k = 0; k < 4; ++k) {
      const vtkIdType spoke[2] = {c, corner[k]};
      const vtkIdType edge[2] = {corner[k], corner[(k + 1) % 4]};
      for (const vtkIdType* ids : {spoke, edge}) {
        lines->InsertNextCell(2, ids);
        colors->InsertNextTypedTuple(f.color.data());
      }
    }
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetLines(lines);
  poly->GetCellData()->SetScalars(colors);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  mapper->SetColorModeToDirectScalars();
  mapper->SetScalarModeToUseCellData();
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetLineWidth(static_cast<float>(line_width));
  actor->GetProperty()->LightingOff();
  return actor;
}

// Places the camera behind and above v0 (orbited by the options' angles) and
// backs it off until the renderer's props are all in view (distance_scale does
// not apply).
void FrameOverview(vtkRenderer* renderer,
                   const PointCloudViewOptions& options) {
  vtkCamera* camera = renderer->GetActiveCamera();
  camera->SetFocalPoint(0.0, 0.0, 1.0);
  camera->SetPosition(0.0, 0.0, 0.0);
  camera->SetViewUp(0.0, -1.0, 0.0);
  camera->SetViewAngle(options.view_angle_deg);
  camera->Azimuth(options.azimuth_deg);
  camera->Elevation(options.elevation_deg);
  camera->OrthogonalizeViewUp();
  renderer->ResetCamera();
  // ResetCamera fits the bounding sphere, which leaves a wide border.
  camera->Dolly(1.3);
  renderer->ResetCameraClippingRange();
}

// Builds the renderer of a cloud with the camera of `options`, point sizes,
// line widths and the title's font times `scale`.
vtkSmartPointer<vtkRenderer> MakeCloudRenderer(
    vtkPolyData* poly, const PointCloud& cloud,
    const PointCloudViewOptions& options, int width, int height, double scale) {
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  mapper->SetColorModeToDirectScalars();
  mapper->SetScalarModeToUsePointData();
  mapper->ScalarVisibilityOn();
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetPointSize(
      static_cast<float>(options.point_size * scale));
  actor->GetProperty()->LightingOff();

  auto renderer = vtkSmartPointer<vtkRenderer>::New();
  const Rgb8& bg = options.background;
  renderer->SetBackground(bg[0] / 255.0, bg[1] / 255.0, bg[2] / 255.0);
  renderer->AddActor(actor);
  if (!options.frusta.empty()) {
    renderer->AddActor(
        FrustaActor(options.frusta, options.frustum_line_width * scale));
  }

  // Centre: the per-axis median, robust to far-away outliers.
  Eigen::Vector3d centre;
  std::vector<float> values(cloud.size());
  for (int a = 0; a < 3; ++a) {
    for (size_t i = 0; i < cloud.size(); ++i) values[i] = cloud.points[i][a];
    std::nth_element(values.begin(), values.begin() + values.size() / 2,
                     values.end());
    centre[a] = values[values.size() / 2];
  }
  vtkCamera* camera = renderer->GetActiveCamera();
  // v0's camera: at the origin, looking down +z, image y down (so VTK's up is
  // -y).
  const double distance =
      std::max(centre.norm(), 1e-3) * options.distance_scale;
  const Eigen::Vector3d dir = centre.norm() > 1e-9
                                  ? Eigen::Vector3d(centre.normalized())
                                  : Eigen::Vector3d(0, 0, 1);
  const Eigen::Vector3d position = centre - distance * dir;
  camera->SetFocalPoint(centre.x(), centre.y(), centre.z());
  camera->SetPosition(position.x(), position.y(), position.z());
  camera->SetViewUp(0.0, -1.0, 0.0);
  camera->SetViewAngle(options.view_angle_deg);
  camera->Azimuth(options.azimuth_deg);
  camera->Elevation(options.elevation_deg);
  camera->OrthogonalizeViewUp();
  renderer->ResetCameraClippingRange();
  if (options.viewpoint == CloudViewpoint::kOverview)
    FrameOverview(renderer, options);

  if (!options.title.empty()) {
    auto text = vtkSmartPointer<vtkTextActor>::New();
    text->SetInput(options.title.c_str());
    vtkTextProperty* prop = text->GetTextProperty();
    prop->SetFontSize(static_cast<int>(std::lround(16 * scale)));
    const double lum = (bg[0] + bg[1] + bg[2]) / (3.0 * 255.0);
    const double tc = lum > 0.5 ? 0.0 : 1.0;
    prop->SetColor(tc, tc, tc);
    prop->SetJustificationToCentered();
    prop->SetVerticalJustificationToTop();
    text->SetDisplayPosition(width / 2,
                             height - static_cast<int>(std::lround(6 * scale)));
    renderer->AddActor2D(text);
  }
  return renderer;
}

}  // namespace

void PointCloud::Append(const PointCloud& other) {
  points.insert(points.end(), other.points.begin(), other.points.end());
  colors.insert(colors.end(), other.colors.begin(), other.colors.end());
}

void BackProjectOptions::Check() const {
  REGNET_CHECK(stride >= 1)
      << "point cloud stride must be >= 1, got " << stride;
  REGNET_CHECK(max_depth >= 0.0) << "max depth must be >= 0, got " << max_depth;
  REGNET_CHECK(tint_weight >= 0.0 && tint_weight <= 1.0)
      << "tint weight must be in [0, 1], got " << tint_weight;
}

PointCloud BackProjectView(const ImageRgb8& image, const ImageF& depth,
                           const PinholeCamera& camera,
                           const Rigid3d& out_from_cam,
                           const BackProjectOptions& options) {
  options.Check();
  REGNET_CHECK(!depth.empty()) << "back-projection needs a depth map";
  REGNET_CHECK(image.channels() == 3 && image.width() == depth.width() &&
               image.height() == depth.height())
      << "back-projection needs an RGB8 image of the depth's size ("
      << depth.width() << "x" << depth.height() << "), got " << image.width()
      << "x" << image.height() << "x" << image.channels();
  PointCloud cloud;
  const double w = options.tint_weight;
  for (int y = 0; y < depth.height(); y += options.stride) {
    for (int x = 0; x < depth.width(); x += options.stride) {
      const float d = depth.at(x, y);
      if (!(d > 0.0f) || !std::isfinite(d)) continue;
      if (options.max_depth > 0.0 && d > options.max_depth) continue;
      const Eigen::Vector3d p =
          out_from_cam * camera.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5), d);
      cloud.points.push_back(p.cast<float>());
      Rgb8 c;
      for (int k = 0; k < 3; ++k) {
        c[k] = static_cast<uint8_t>(
            std::lround((1.0 - w) * image.at(x, y, k) + w * options.tint[k]));
      }
      cloud.colors.push_back(c);
    }
  }
  return cloud;
}

void WritePly(const PointCloud& cloud, const std::string& path) {
  REGNET_CHECK(cloud.points.size() == cloud.colors.size())
      << path << ": point cloud has " << cloud.points.size() << " points but "
      << cloud.colors.size() << " colours";
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment regnet point cloud\n"
         << "element vertex " << cloud.size() << "\n"
         << "property float x\nproperty float y\nproperty float z\n"
         << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
         << "end_header\n";
  std::string bytes = header.str();
  const size_t offset = bytes.size();
  bytes.resize(offset + cloud.size() * 15);
  char* dst = &bytes[offset];
  for (size_t i = 0; i < cloud.size(); ++i) {
    // x86 and ARM are little-endian, as the header says.
    std::memcpy(dst, cloud.points[i].data(), 12);
    std::memcpy(dst + 12, cloud.colors[i].data(), 3);
    dst += 15;
  }
  WriteFileAtomic(path, bytes);
}

PointCloud ReadPly(const std::string& path) {
  const std::string bytes = ReadFile(path);
  const size_t end = bytes.find("end_header\n");
  REGNET_CHECK(bytes.rfind("ply\n", 0) == 0 && end != std::string::npos)
      << path << ": not a PLY file";
  std::istringstream header(bytes.substr(0, end));
  std::string line, format;
  size_t count = 0;
  std::vector<std::string> props;
  while (std::getline(header, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") ls >> format;
    if (word == "element") {
      std::string name;
      ls >> name >> count;
      REGNET_CHECK(name == "vertex")
          << path << ": unexpected PLY element " << name;
    }
    if (word == "property") {
      std::string type, name;
      ls >> type >> name;
      props.push_back(type + " " + name);
    }
  }
  const std::vector<std::string> expected = {"float x",     "float y",
                                             "float z",     "uchar red",
                                             "uchar green", "uchar blue"};
  REGNET_CHECK(props == expected)
      << path
      << ": expected vertex properties x y z (float) red green blue (uchar)";
  PointCloud cloud;
  cloud.points.resize(count);
  cloud.colors.resize(count);
  const size_t body = end + std::strlen("end_header\n");
  if (format == "binary_little_endian") {
    REGNET_CHECK(bytes.size() >= body + count * 15)
        << path << ": PLY body is truncated (" << count
        << " vertices expected)";
    const char* src = bytes.data() + body;
    for (size_t i = 0; i < count; ++i) {
      std::memcpy(cloud.points[i].data(), src, 12);
      std::memcpy(cloud.colors[i].data(), src + 12, 3);
      src += 15;
    }
  } else {
    REGNET_CHECK(format == "ascii")
        << path << ": unsupported PLY format " << format;
    std::istringstream in(bytes.substr(body));
    for (size_t i = 0; i < count; ++i) {
      int r, g, b;
      in >> cloud.points[i].x() >> cloud.points[i].y() >> cloud.points[i].z() >>
          r >> g >> b;
      REGNET_CHECK(static_cast<bool>(in)) << path << ": PLY body is truncated";
      cloud.colors[i] = {static_cast<uint8_t>(r), static_cast<uint8_t>(g),
                         static_cast<uint8_t>(b)};
    }
  }
  return cloud;
}

void PointCloudViewOptions::Check() const {
  REGNET_CHECK(width >= 16 && height >= 16)
      << "point cloud view size must be at least 16x16, got " << width << "x"
      << height;
  REGNET_CHECK(distance_scale > 0.0)
      << "point cloud view distance scale must be > 0, got " << distance_scale;
  REGNET_CHECK(view_angle_deg > 1.0 && view_angle_deg < 179.0)
      << "point cloud view angle must be in (1, 179) deg, got "
      << view_angle_deg;
  REGNET_CHECK(point_size > 0.0)
      << "point size must be > 0, got " << point_size;
  REGNET_CHECK(frustum_line_width > 0.0)
      << "frustum line width must be > 0, got " << frustum_line_width;
  for (const CameraFrustum& f : frusta) {
    REGNET_CHECK(f.image_width > 0 && f.image_height > 0 && f.depth > 0.0)
        << "a camera frustum needs a positive image size and depth";
  }
}

PointCloudRender RenderPointCloud(const PointCloud& cloud,
                                  const PointCloudViewOptions& options) {
  options.Check();
  REGNET_CHECK(cloud.size() > 0) << "cannot render an empty point cloud";
  REGNET_CHECK(cloud.points.size() == cloud.colors.size())
      << "point cloud has " << cloud.points.size() << " points but "
      << cloud.colors.size() << " colours";
  auto window = internal::MakeOffscreenWindow(options.width, options.height,
                                              "rendering a point cloud");
  auto poly = ToPolyData(cloud);
  window->AddRenderer(MakeCloudRenderer(poly, cloud, options, options.width,
                                        options.height, 1.0));
  PointCloudRender result;
  result.image = internal::CaptureWindow(window);
  result.num_points = static_cast<size_t>(poly->GetNumberOfPoints());
  return result;
}

void WritePointCloudView(const PointCloud& cloud,
                         const PointCloudViewOptions& options,
                         const FigureOutputOptions& output,
                         const std::string& path) {
  options.Check();
  REGNET_CHECK(cloud.size() > 0) << "cannot render an empty point cloud";
  auto poly = ToPolyData(cloud);
  internal::WriteFigureFiles(
      output, options.width, options.height,
      [&](const FigureCanvas& canvas) {
        auto window = internal::MakeOffscreenWindow(canvas.width, canvas.height,
                                                    "rendering a point cloud");
        window->AddRenderer(MakeCloudRenderer(poly, cloud, options,
                                              canvas.width, canvas.height,
                                              canvas.pixels_per_point));
        return window;
      },
      path);
}

void ShowPointCloud(const PointCloud& cloud,
                    const PointCloudViewOptions& options) {
  options.Check();
  REGNET_CHECK(cloud.size() > 0) << "cannot show an empty point cloud";
  // A window on a private Xvfb would wait for input nobody can give.
  const char* display = std::getenv("DISPLAY");
  REGNET_CHECK(display != nullptr && display[0] != '\0' &&
               PrivateXvfbDisplay().empty())
      << "the interactive point cloud view needs a screen (DISPLAY is not "
         "set); render to a file with --out instead";
  RequireDisplay("the interactive point cloud view");
  auto poly = ToPolyData(cloud);
  auto window = vtkSmartPointer<vtkRenderWindow>::New();
  window->SetSize(options.width, options.height);
  window->SetWindowName(options.title.empty() ? "regnet view"
                                              : options.title.c_str());
  window->AddRenderer(MakeCloudRenderer(poly, cloud, options, options.width,
                                        options.height, 1.0));
  auto interactor = vtkSmartPointer<vtkRenderWindowInteractor>::New();
  interactor->SetRenderWindow(window);
  auto style = vtkSmartPointer<vtkInteractorStyleTrackballCamera>::New();
  interactor->SetInteractorStyle(style);
  window->Render();
  interactor->Initialize();
  interactor->Start();
}

}  // namespace regnet
