#include "tools/pair_figure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "viz/pair_warp.h"

namespace regnet {
namespace {

std::string Fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

// Depth with invalid pixels as NaN and a robust display range.
ImagePanel DepthPanel(const ImageF& depth) {
  ImageF shown = depth;
  std::vector<float> valid;
  for (float& d : shown.vector()) {
    if (d > 0.0f && std::isfinite(d)) {
      valid.push_back(d);
    } else {
      d = std::numeric_limits<float>::quiet_NaN();
    }
  }
  double lo = 0.0, hi = 1.0;
  if (!valid.empty()) {
    std::sort(valid.begin(), valid.end());
    lo = valid[valid.size() * 2 / 100];
    hi = valid[std::min(valid.size() - 1, valid.size() * 98 / 100)];
    if (!(hi > lo)) hi = lo + 1e-3;
  }
  return ImagePanel::Scalar("D0 (v0 depth)", shown, ColorMap::kViridis, lo, hi,
                            "depth (data units)");
}

}  // namespace

void FillErrors(const ImagePair& pair, PoseEstimate* e) {
  e->motion = ComputeMotionErrors(pair.cam1_from_cam0(), e->cam1_from_cam0);
  e->reprojection_pct =
      pair.v0.depth.empty()
          ? std::numeric_limits<double>::quiet_NaN()
          : ReprojectionErrorPercent(pair, e->cam1_from_cam0, e->depth0);
}

PoseEstimate GroundTruth(const ImagePair& pair) {
  PoseEstimate e;
  e.label = "ground truth";
  e.cam1_from_cam0 = pair.cam1_from_cam0();
  e.is_ground_truth = true;
  FillErrors(pair, &e);
  return e;
}

PoseEstimate EstimateOf(const ImagePair& pair, const std::string& label,
                        const Rigid3d& cam1_from_cam0) {
  PoseEstimate e;
  e.label = label;
  e.cam1_from_cam0 = cam1_from_cam0;
  FillErrors(pair, &e);
  return e;
}

std::string ErrorText(const PoseEstimate& e) {
  if (e.is_ground_truth) return e.label;
  return e.label + ": rot " + Fmt("%.2f", e.motion.rotation_deg) +
         " deg, trans " + Fmt("%.2f", e.motion.translation_deg) +
         " deg, reproj " + Fmt("%.2f", e.reprojection_pct) + " %";
}

Figure QualitativeFigure(const ImagePair& pair, const PoseEstimate& primary,
                         const PoseEstimate& second, double error_max,
                         double* identity_reprojection_pct) {
  PoseEstimate initial;
  initial.label = "identity (initial)";
  FillErrors(pair, &initial);
  *identity_reprojection_pct = initial.reprojection_pct;
  const WarpedTarget w_primary =
      WarpTargetIntoSource(pair, primary.cam1_from_cam0, primary.depth0);
  const WarpedTarget w_second =
      WarpTargetIntoSource(pair, second.cam1_from_cam0, second.depth0);
  const WarpedTarget w_initial =
      WarpTargetIntoSource(pair, initial.cam1_from_cam0);
  // abs(), not |x|: VTK exports text with a "|" as glyph paths, not text.
  auto error_panel = [&](const std::string& label, const WarpedTarget& w) {
    return ImagePanel::Scalar(
        "abs(I1 - I2w) " + label + ", mean " + Fmt("%.3f", w.mean_error),
        w.error, ColorMap::kInferno, 0.0, error_max, "grey levels (0-1)");
  };
  Figure figure;
  figure.title =
      pair.name + "   " + ErrorText(primary) + "   vs   " + ErrorText(second);
  figure.panels = {
      ImagePanel::Rgb("I1 (v0)", pair.v0.image),
      ImagePanel::Rgb("I2 (v1)", pair.v1.image),
      ImagePanel::Rgb("I2 warped, " + primary.label, w_primary.image),
      error_panel(primary.label, w_primary),
      DepthPanel(primary.depth0.empty() ? pair.v0.depth : primary.depth0),
      error_panel("identity", w_initial),
      ImagePanel::Rgb("I2 warped, " + second.label, w_second.image),
      error_panel(second.label, w_second),
  };
  return figure;
}

FigureOptions QualitativeFigureOptions(int panel_width) {
  FigureOptions options;
  options.columns = 4;
  options.panel_width = panel_width;
  options.title_font_size = 16;
  options.panel_title_font_size = 13;
  return options;
}

}  // namespace regnet
