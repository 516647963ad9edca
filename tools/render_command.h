#pragma once

#include <string>

#include "loaders/io/dataset.h"
#include "viz/figure_output.h"

namespace regnet {

// Which pair `regnet render` and `regnet view` draw and where its pose comes
// from.
struct PairPoseOptions {
  // The dataset: a DeMoN .h5 file, a TUM RGB-D directory or a converted
  // directory.
  std::string data;
  // Name of the pair to draw (--pair).
  std::string pair;
  // Register the pair with this method from the identity pose (--method).
  std::string method;
  // Or take the pose from a `regnet register --json` file (--result).
  std::string result;
  // Model file for the learned methods (--model).
  std::string model;
  // rgbd or mono (--mode).
  std::string mode = "rgbd";
  // LM iterations per pyramid level (--iterations), >= 0.
  int iterations = 5;
  // Working resolution "WxH" (--size); "" = the stored size.
  std::string size;
  // CPU threads of the method (--threads), >= 1.
  int threads = 2;
  // How TUM sequences are paired (--tum-*).
  DatasetOptions dataset;

  void Check() const;
};

// How the point clouds of the pair are drawn.
struct CloudOptions {
  // Back-project every n-th pixel (--stride), >= 1.
  int stride = 2;
  // Blend the image colours towards one colour per cloud (v0, the source,
  // orange; v1, the target, blue) by this weight in [0, 1] (--tint); 1 = the
  // two colours alone, 0 = the images' colours.
  double tint = 1.0;
  // Viewpoint (--viewpoint): "v0" (v0's camera, orbited) or "overview"
  // (behind and above both cameras, their frusta drawn).
  std::string viewpoint = "v0";
  // Viewpoint: orbit about the cloud and elevation in degrees (--azimuth,
  // --elevation), distance as a multiple of v0's distance (--distance, > 0).
  double azimuth = 30.0;
  double elevation = 20.0;
  double distance = 1.5;
  // Size of the cloud view in pixels (--view-width, --view-height), >= 1.
  int width = 480;
  int height = 360;

  void Check() const;
};

// `regnet render DATA --pair P --out FIG.png`: the qualitative figure.
struct RenderCommandOptions {
  // The pair and its estimated pose (exactly one of --method and --result).
  PairPoseOptions pose;
  // Second column (--compare): gt (ground truth) or another method.
  std::string compare = "gt";
  // Output figure (--out); its extension is replaced per format.
  std::string out;
  // Formats, physical size and DPI of the figures (--format, --figure-size,
  // --dpi).
  FigureOutputOptions output;
  // Upper end of the error maps' colour range (--error-max), > 0.
  double error_max = 1.0;
  // Width of each panel in pixels (--panel-width), >= 1.
  int panel_width = 300;
  // Also render the point clouds (estimate | comparison) to this PNG
  // (--cloud); "" = no.
  std::string cloud_png;
  // Also write the estimated point cloud as PLY (--ply); "" = no.
  std::string ply;
  // How the clouds are drawn.
  CloudOptions cloud;
  // Replace existing --out, --cloud and --ply files (--force); without it
  // they are refused.
  bool force = false;

  void Check() const;
};

// Writes the figure (and the cloud PNG and PLY when asked) and prints what it
// wrote with the errors of each pose on stdout. Needs an X display.
void RenderCommand(const RenderCommandOptions& options);

// `regnet view DATA --pair P`: the registered pair's point cloud.
struct ViewCommandOptions {
  // The pair and its estimated pose (exactly one of --method and --result,
  // unless gt).
  PairPoseOptions pose;
  // Use the ground-truth pose (--gt).
  bool gt = false;
  // Render offscreen to this file instead of opening a window (--out); its
  // extension is replaced per format.
  std::string out;
  // Formats, physical size and DPI of --out.
  FigureOutputOptions output;
  // Also write the cloud as PLY (--ply); "" = no.
  std::string ply;
  // How the cloud is drawn.
  CloudOptions cloud;
  // Replace existing --out and --ply files (--force); without it they are
  // refused.
  bool force = false;

  void Check() const;
};

// Shows the cloud in an interactive window, or renders it to options.out.
// Needs an X display.
void ViewCommand(const ViewCommandOptions& options);

}  // namespace regnet
