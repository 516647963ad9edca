// `regnet render` (the paper's qualitative figure, optionally the point clouds)
// and `regnet view` (the registered pair's point cloud, interactive or to PNG).
#include "tools/render_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/eval/evaluation.h"
#include "core/eval/metrics.h"
#include "core/methods/registration_method.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "loaders/io/dataset.h"
#include "tools/command_util.h"
#include "tools/commands.h"
#include "tools/pair_figure.h"
#include "viz/display.h"
#include "viz/figure.h"
#include "viz/pair_warp.h"
#include "viz/png.h"
#include "viz/point_cloud.h"

namespace regnet {
namespace {

using json = nlohmann::json;

void AddPoseOptions(CLI::App& app, PairPoseOptions* a) {
  app.add_option("DATA", a->data,
                 "DeMoN .h5 file, TUM directory or pair directory")
      ->required();
  app.add_option("--pair", a->pair, "name of the pair to draw")->required();
  app.add_option("--method", a->method,
                 "register the pair with this method (from the identity pose)");
  app.add_option("--result", a->result,
                 "take the pose from a `regnet register --json` file instead");
  app.add_option("--model", a->model, "model file for the learned methods");
  app.add_option("--mode", a->mode, "rgbd or mono")->capture_default_str();
  AddIntOption(app, "--iterations", &a->iterations,
               "LM iterations per pyramid level", kItersRange);
  AddSizeOption(app, &a->size, "working resolution WxH (default: stored)");
  AddIntOption(app, "--threads", &a->threads, "CPU threads of the method",
               kThreadsRange);
  AddDatasetOptions(app, &a->dataset);
}

PoseEstimate RunMethod(const std::string& name, const ImagePair& pair,
                       const PairPoseOptions& a) {
  MethodOptions options;
  options.mode = ParseDepthMode(a.mode);
  options.iterations_per_level = a.iterations;
  options.model_path = a.model;
  options.num_threads = a.threads;
  if (!a.size.empty()) ParseSize(a.size, &options.width, &options.height);
  auto method = CreateRegistrationMethod(name, options);
  ImagePair input = pair;
  if (options.mode == DepthMode::kMono) {
    input.v0.depth = ImageF();
    input.v1.depth = ImageF();
  }
  const RegistrationResult result =
      method->Register(input, Rigid3d::Identity());
  std::fprintf(stderr, "%s on %s: %s\n", name.c_str(), pair.name.c_str(),
               result.summary.BriefReport().c_str());
  PoseEstimate e;
  e.label = name;
  e.cam1_from_cam0 = result.cam1_from_cam0;
  e.depth0 = result.depth0;
  if (!e.depth0.empty() && (e.depth0.width() != pair.v0.image.width() ||
                            e.depth0.height() != pair.v0.image.height())) {
    e.depth0 = ImageF();  // not at v0's stored size: fall back to D0
  }
  FillErrors(pair, &e);
  return e;
}

Eigen::Matrix3d ReadRotation(const json& r, const std::string& where) {
  Eigen::Matrix3d m;
  if (r.is_array() && r.size() == 3 && r[0].is_array()) {
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) m(i, k) = r.at(i).at(k).get<double>();
    }
  } else if (r.is_array() && r.size() == 9) {
    for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = r[i].get<double>();
  } else {
    REGNET_THROW() << where
                   << ": R must be 3x3 (nested, row-major) or 9 numbers";
  }
  return m;
}

// The pose of `pair_name` in a `regnet register --json` file: {"pairs":
// [{"name", "R", "t", ...}], "method": ...} (a bare array of entries, and
// "pair" for "name", are accepted too).
PoseEstimate ReadResult(const std::string& path, const ImagePair& pair) {
  json j;
  try {
    j = json::parse(ReadFile(path));
  } catch (const json::exception& e) {
    REGNET_THROW() << path << ": not valid JSON (" << e.what() << ")";
  }
  const json* entries =
      j.is_array() ? &j : (j.contains("pairs") ? &j["pairs"] : nullptr);
  REGNET_CHECK(entries != nullptr && entries->is_array())
      << path << ": expected a \"pairs\" array of {name, R, t}";
  for (const json& entry : *entries) {
    const std::string name =
        entry.contains("name")   ? entry["name"].get<std::string>()
        : entry.contains("pair") ? entry["pair"].get<std::string>()
                                 : "";
    if (name != pair.name) continue;
    const std::string where = path + ", pair '" + name + "'";
    REGNET_CHECK(entry.contains("R") && entry.contains("t") &&
                 entry["t"].is_array() && entry["t"].size() == 3)
        << where << ": needs R (3x3) and t (3 numbers)";
    PoseEstimate e;
    e.cam1_from_cam0.rotation = ReadRotation(entry["R"], where);
    for (int i = 0; i < 3; ++i)
      e.cam1_from_cam0.translation[i] = entry["t"][i].get<double>();
    e.label =
        entry.contains("method") ? entry["method"].get<std::string>()
        : (j.is_object() && j.contains("method") && j["method"].is_string())
            ? j["method"].get<std::string>()
            : std::filesystem::path(path).filename().string();
    FillErrors(pair, &e);
    return e;
  }
  REGNET_THROW() << path << ": no entry for pair '" << pair.name << "'";
}

ImagePair LoadPair(const PairPoseOptions& a) {
  auto dataset = OpenDataset(a.data, a.dataset);
  return dataset->ReadPair(dataset->IndexOf(a.pair));
}

void CheckOnePoseSource(const PairPoseOptions& a) {
  REGNET_CHECK(a.method.empty() != a.result.empty())
      << "give exactly one of --method M and --result FILE";
}

PoseEstimate PrimaryEstimate(const ImagePair& pair, const PairPoseOptions& a) {
  CheckOnePoseSource(a);
  return a.method.empty() ? ReadResult(a.result, pair)
                          : RunMethod(a.method, pair, a);
}

// The two clouds: v0 in its own frame, v1 moved into v0's frame by the
// estimate.
PointCloud PairCloud(const ImagePair& pair, const PoseEstimate& e, int stride,
                     double tint) {
  BackProjectOptions o;
  o.stride = stride;
  o.tint_weight = tint;
  o.tint = kSourceCloudColor;
  const ImageF& d0 = e.depth0.empty() ? pair.v0.depth : e.depth0;
  PointCloud cloud;
  if (!d0.empty()) {
    cloud = BackProjectView(pair.v0.image, d0, pair.v0.camera,
                            Rigid3d::Identity(), o);
  }
  if (!pair.v1.depth.empty()) {
    o.tint = kTargetCloudColor;
    cloud.Append(BackProjectView(pair.v1.image, pair.v1.depth, pair.v1.camera,
                                 e.cam1_from_cam0.Inverse(), o));
  }
  REGNET_CHECK(cloud.size() > 0)
      << "pair '" << pair.name
      << "': no view has depth, nothing to back-project";
  return cloud;
}

void AddCloudOptions(CLI::App& app, CloudOptions* c) {
  app.add_option("--stride", c->stride, "back-project every n-th pixel")
      ->capture_default_str();
  app.add_option("--tint", c->tint,
                 "colour v0 (source) orange and v1 (target) blue by this "
                 "weight in [0, 1] over the images' colours (1: flat colours)")
      ->capture_default_str();
  app.add_option("--viewpoint", c->viewpoint,
                 "v0 (v0's camera orbited by --azimuth, --elevation) or "
                 "overview (behind and above both cameras, frusta drawn)")
      ->capture_default_str();
  app.add_option("--azimuth", c->azimuth,
                 "viewpoint: orbit about the cloud (deg)")
      ->capture_default_str();
  app.add_option("--elevation", c->elevation, "viewpoint: elevation (deg)")
      ->capture_default_str();
  app.add_option("--distance", c->distance,
                 "viewpoint: distance as a multiple of v0's distance")
      ->capture_default_str();
  app.add_option("--view-width", c->width, "cloud view width in pixels")
      ->capture_default_str();
  app.add_option("--view-height", c->height, "cloud view height in pixels")
      ->capture_default_str();
}

// The frusta of both views under the estimate, the image plane at 0.3 times
// v0's median depth.
std::vector<CameraFrustum> PairFrusta(const ImagePair& pair,
                                      const PoseEstimate& e) {
  std::vector<float> depths;
  for (float d : pair.v0.depth.vector())
    if (d > 0.0f && std::isfinite(d)) depths.push_back(d);
  double depth = 1.0;
  if (!depths.empty()) {
    std::nth_element(depths.begin(), depths.begin() + depths.size() / 2,
                     depths.end());
    depth = 0.3 * depths[depths.size() / 2];
  }
  CameraFrustum f0{pair.v0.camera,
                   pair.v0.image.width(),
                   pair.v0.image.height(),
                   Rigid3d::Identity(),
                   depth,
                   kSourceCloudColor};
  CameraFrustum f1{pair.v1.camera,
                   pair.v1.image.width(),
                   pair.v1.image.height(),
                   e.cam1_from_cam0.Inverse(),
                   depth,
                   kTargetCloudColor};
  return {f0, f1};
}

PointCloudViewOptions ViewOptions(const CloudOptions& c,
                                  const std::string& title,
                                  const ImagePair& pair,
                                  const PoseEstimate& e) {
  PointCloudViewOptions v;
  if (c.viewpoint == "overview") {
    v.viewpoint = CloudViewpoint::kOverview;
    v.frusta = PairFrusta(pair, e);
  }
  v.width = c.width;
  v.height = c.height;
  v.azimuth_deg = c.azimuth;
  v.elevation_deg = c.elevation;
  v.distance_scale = c.distance;
  v.title = title;
  return v;
}

// The files written for `path`, for the report on stdout.
std::string WrittenFiles(const std::string& path,
                         const FigureOutputOptions& output) {
  std::string list;
  for (const FigureFormat f : output.formats)
    list += (list.empty() ? "" : ", ") + FigurePath(path, f);
  return list;
}

// The clouds of the estimate and the comparison side by side, to `path`;
// the clouds are rendered at the figure's raster resolution.
void WriteCloudFigure(const ImagePair& pair, const PoseEstimate& primary,
                      const PoseEstimate& second, const CloudOptions& cloud,
                      const FigureOutputOptions& output,
                      const std::string& path) {
  Figure clouds;
  clouds.title = pair.name + ": v0 (orange) and v1 (blue) back-projected, " +
                 "v1 moved into v0";
  const double s = std::min(output.PixelsPerPoint(),
                            4096.0 / std::max(cloud.width, cloud.height));
  for (const PoseEstimate* e : {&primary, &second}) {
    const PointCloud c = PairCloud(pair, *e, cloud.stride, cloud.tint);
    PointCloudViewOptions view = ViewOptions(cloud, "", pair, *e);
    view.width = static_cast<int>(std::lround(cloud.width * s));
    view.height = static_cast<int>(std::lround(cloud.height * s));
    view.point_size *= s;
    view.frustum_line_width *= s;
    clouds.panels.push_back(
        ImagePanel::Rgb(ErrorText(*e), RenderPointCloud(c, view).image));
  }
  FigureOptions options;
  options.columns = 2;
  options.panel_width = cloud.width;
  options.panel_title_font_size = 13;
  WriteFigure(clouds, options, output, path);
}

}  // namespace

void PairPoseOptions::Check() const {
  REGNET_CHECK(!data.empty()) << "the dataset DATA is required";
  REGNET_CHECK(!pair.empty()) << "--pair is required";
  REGNET_CHECK(mode == "rgbd" || mode == "mono")
      << "--mode must be rgbd or mono, got '" << mode << "'";
  CheckInRange("--iterations", iterations, kItersRange);
  CheckInRange("--threads", threads, kThreadsRange);
  int width = 0, height = 0;
  if (!size.empty()) ParseSize(size, &width, &height);
  CheckDatasetOptions(dataset);
  CheckInputFile(model, "--model");
  CheckInputFile(result, "--result");
}

void CloudOptions::Check() const {
  REGNET_CHECK(stride >= 1) << "--stride must be >= 1, got " << stride;
  REGNET_CHECK(tint >= 0.0 && tint <= 1.0)
      << "--tint must be in [0, 1], got " << tint;
  REGNET_CHECK(distance > 0.0) << "--distance must be > 0, got " << distance;
  REGNET_CHECK(width >= 1 && height >= 1)
      << "--view-width and --view-height must be >= 1, got " << width << "x"
      << height;
  REGNET_CHECK(viewpoint == "v0" || viewpoint == "overview")
      << "--viewpoint must be v0 or overview, got '" << viewpoint << "'";
}

void RenderCommandOptions::Check() const {
  pose.Check();
  CheckOnePoseSource(pose);
  REGNET_CHECK(!out.empty()) << "--out is required";
  REGNET_CHECK(error_max > 0.0) << "--error-max must be > 0, got " << error_max;
  REGNET_CHECK(panel_width >= 1)
      << "--panel-width must be >= 1, got " << panel_width;
  cloud.Check();
  CheckOutputPath(out, "--out", force);
  CheckOutputPath(cloud_png, "--cloud", force);
  CheckOutputPath(ply, "--ply", force);
  output.Check();
}

void RenderCommand(const RenderCommandOptions& options) {
  options.Check();
  RequireDisplay("regnet render");
  const ImagePair pair = LoadPair(options.pose);
  REGNET_CHECK(!pair.v0.depth.empty())
      << "pair '" << pair.name
      << "': v0 has no depth; the warped panels need it";
  const PoseEstimate primary = PrimaryEstimate(pair, options.pose);
  const PoseEstimate second =
      options.compare == "gt" ? GroundTruth(pair)
                              : RunMethod(options.compare, pair, options.pose);
  double identity_pct = 0.0;
  const Figure figure = QualitativeFigure(pair, primary, second,
                                          options.error_max, &identity_pct);
  WriteFigure(figure, QualitativeFigureOptions(options.panel_width),
              options.output, options.out);
  std::printf("wrote %s\n  %s\n  %s\n  identity: reproj %.2f %%\n",
              WrittenFiles(options.out, options.output).c_str(),
              ErrorText(primary).c_str(), ErrorText(second).c_str(),
              identity_pct);

  if (!options.ply.empty()) {
    const PointCloud c =
        PairCloud(pair, primary, options.cloud.stride, options.cloud.tint);
    WritePly(c, options.ply);
    std::printf("wrote %s (%zu points)\n", options.ply.c_str(), c.size());
  }
  if (!options.cloud_png.empty()) {
    WriteCloudFigure(pair, primary, second, options.cloud, options.output,
                     options.cloud_png);
    std::printf("wrote %s\n",
                WrittenFiles(options.cloud_png, options.output).c_str());
  }
}

void ViewCommandOptions::Check() const {
  pose.Check();
  if (!gt) CheckOnePoseSource(pose);
  cloud.Check();
  CheckOutputPath(out, "--out", force);
  CheckOutputPath(ply, "--ply", force);
  output.Check();
}

void ViewCommand(const ViewCommandOptions& options) {
  options.Check();
  RequireDisplay("regnet view");
  const ImagePair pair = LoadPair(options.pose);
  const PoseEstimate e =
      options.gt ? GroundTruth(pair) : PrimaryEstimate(pair, options.pose);
  const PointCloud c =
      PairCloud(pair, e, options.cloud.stride, options.cloud.tint);
  std::printf("%s: %zu points; %s\n", pair.name.c_str(), c.size(),
              ErrorText(e).c_str());
  if (!options.ply.empty()) {
    WritePly(c, options.ply);
    std::printf("wrote %s\n", options.ply.c_str());
  }
  const PointCloudViewOptions view =
      ViewOptions(options.cloud, pair.name + ": " + ErrorText(e), pair, e);
  if (!options.out.empty()) {
    WritePointCloudView(c, view, options.output, options.out);
    std::printf("wrote %s\n",
                WrittenFiles(options.out, options.output).c_str());
  } else {
    ShowPointCloud(c, view);
  }
}

int RunRender(int argc, char** argv) {
  CLI::App app{
      "Render the qualitative figure of one pair: I1, I2, I2 warped into "
      "I1's frame with the estimated pose and depth beside the same with the "
      "ground truth (or a second method), and the photometric error maps "
      "|I1 - warped I2| (grey levels in [0, 1]) with colour bars. Writes PNG, "
      "PDF or SVG (--format); without DISPLAY it renders on a private Xvfb.",
      "regnet render"};
  RenderCommandOptions options;
  AddPoseOptions(app, &options.pose);
  app.add_option("--compare", options.compare,
                 "second column: gt (ground truth) or another method")
      ->capture_default_str();
  app.add_option("--out", options.out,
                 "output figure, e.g. fig.png (the extension is replaced per "
                 "--format)")
      ->required();
  app.add_option(
         "--error-max", options.error_max,
         "upper end of the error maps' colour range (errors are in [0, 1])")
      ->capture_default_str();
  app.add_option("--panel-width", options.panel_width,
                 "width of each panel in pixels")
      ->capture_default_str();
  app.add_option(
      "--cloud", options.cloud_png,
      "also render the point clouds (estimate | comparison) to this figure");
  app.add_option("--ply", options.ply,
                 "also write the estimated point cloud (v0 + moved v1) as PLY");
  AddCloudOptions(app, &options.cloud);
  AddForceOption(app, &options.force);
  FigureOutputFlags figure_flags;
  AddFigureOutputOptions(app, &figure_flags);
  return RunCommand(app, argc, argv, [&]() {
    options.output = figure_flags.Parse();
    RenderCommand(options);
    return 0;
  });
}

int RunView(int argc, char** argv) {
  CLI::App app{
      "Show a registered pair's point cloud: v0 back-projected with its "
      "depth and v1 moved into v0's frame by the estimated pose (or the "
      "ground truth). Opens an interactive window (mouse: rotate, zoom, "
      "pan); with --out it renders the viewpoint to a PNG instead. "
      "Needs an X display.",
      "regnet view"};
  ViewCommandOptions options;
  AddPoseOptions(app, &options.pose);
  AddCloudOptions(app, &options.cloud);
  app.add_flag("--gt", options.gt,
               "use the ground-truth pose (no --method needed)");
  app.add_option("--out", options.out,
                 "render offscreen to this file (PNG, or per --format) "
                 "instead of a window");
  app.add_option("--ply", options.ply, "also write the cloud as PLY");
  AddForceOption(app, &options.force);
  FigureOutputFlags figure_flags;
  AddFigureOutputOptions(app, &figure_flags);
  return RunCommand(app, argc, argv, [&]() {
    options.output = figure_flags.Parse();
    ViewCommand(options);
    return 0;
  });
}

}  // namespace regnet
