#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/image.h"
#include "core/geometry/rigid3.h"
#include "viz/color_map.h"
#include "viz/figure_output.h"

namespace regnet {

// Coloured 3-D points (one colour per point).
struct PointCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<Rgb8> colors;

  size_t size() const { return points.size(); }
  // Appends another cloud's points.
  void Append(const PointCloud& other);
};

struct BackProjectOptions {
  // Use every stride-th pixel in x and y (1 = all).
  int stride = 1;
  // Pixels with depth above this are skipped (0 = no limit).
  double max_depth = 0.0;
  // Colour = (1 - tint_weight) * image colour + tint_weight * tint, so two
  // views can be told apart (0 = the image's own colours).
  double tint_weight = 0.0;
  Rgb8 tint = {255, 128, 0};

  void Check() const;
};

// Back-projects the pixels of one view that have depth > 0 (camera z) through
// its camera (pixel centres at (x + 0.5, y + 0.5)) and moves them into frame
// `out`: X_out = out_from_cam * X_cam. Colours come from `image` (RGB8, same
// size as depth).
PointCloud BackProjectView(const ImageRgb8& image, const ImageF& depth,
                           const PinholeCamera& camera,
                           const Rigid3d& out_from_cam,
                           const BackProjectOptions& options = {});

// Writes a binary little-endian PLY (x y z float, red green blue uchar),
// atomically. Throws regnet::Error naming the path on failure.
void WritePly(const PointCloud& cloud, const std::string& path);

// Reads a PLY written by WritePly (binary little-endian or ASCII with the same
// vertex properties). Throws regnet::Error naming the path for other files.
PointCloud ReadPly(const std::string& path);

// The colours of the two clouds of a registered pair when they are drawn in
// one colour each (as registration viewers show them): the source v0 in
// Okabe-Ito orange, the target v1 in Okabe-Ito blue.
inline constexpr Rgb8 kSourceCloudColor = {230, 159, 0};
inline constexpr Rgb8 kTargetCloudColor = {0, 114, 178};

// A camera drawn as a wireframe pyramid: its centre and the image corners at
// camera-z `depth`, in the cloud's frame.
struct CameraFrustum {
  PinholeCamera camera;
  // Image size of the camera in pixels.
  int image_width = 0;
  int image_height = 0;
  Rigid3d out_from_cam;
  // Distance of the image plane from the centre (cloud units), > 0.
  double depth = 0.1;
  Rgb8 color = {0, 0, 0};
};

// Where the cloud is looked at from.
enum class CloudViewpoint {
  // v0's camera (the cloud is in v0's frame: looking down +z, image y
  // pointing down), orbited by azimuth and elevation about the centre of the
  // cloud.
  kReference,
  // From behind and above v0 (orbited by azimuth and elevation), far enough
  // back that the cloud and every frustum are in view (distance_scale does
  // not apply).
  kOverview,
};

struct PointCloudViewOptions {
  // Output size in pixels.
  int width = 640;
  int height = 480;
  // Orbit about the cloud's centre (median point), degrees.
  double azimuth_deg = 0.0;
  double elevation_deg = 0.0;
  // Camera distance to the centre as a multiple of the reference distance
  // (> 1 moves back).
  double distance_scale = 1.0;
  // Vertical field of view, degrees.
  double view_angle_deg = 50.0;
  // Rendered point size in pixels.
  double point_size = 2.0;
  CloudViewpoint viewpoint = CloudViewpoint::kReference;
  // Cameras drawn over the cloud.
  std::vector<CameraFrustum> frusta;
  // Line width of the frusta in pixels.
  double frustum_line_width = 2.0;
  // Title drawn at the top (empty = none).
  std::string title;
  Rgb8 background = {255, 255, 255};

  void Check() const;
};

struct PointCloudRender {
  ImageRgb8 image;
  // Points handed to VTK (read back from the poly data).
  size_t num_points = 0;
};

// Renders the cloud offscreen into memory. Throws regnet::Error for an empty
// cloud or without a display.
PointCloudRender RenderPointCloud(const PointCloud& cloud,
                                  const PointCloudViewOptions& options = {});

// Writes the rendered cloud in every format of `output` (FigurePath(path,
// format)), atomically; the vector pages hold the title as text over a raster
// of the cloud.
void WritePointCloudView(const PointCloud& cloud,
                         const PointCloudViewOptions& options,
                         const FigureOutputOptions& output,
                         const std::string& path);

// Opens an interactive window (trackball camera) on the cloud and returns when
// it is closed. Throws regnet::Error without a screen (DISPLAY unset: a
// private Xvfb would show the window to nobody).
void ShowPointCloud(const PointCloud& cloud,
                    const PointCloudViewOptions& options = {});

}  // namespace regnet
