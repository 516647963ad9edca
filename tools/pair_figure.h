#pragma once

// The paper's qualitative figure of one registered pair, shared by `regnet
// render` and the HTML report of `regnet eval`.

#include <string>

#include "core/eval/metrics.h"
#include "core/geometry/image_pair.h"
#include "viz/figure.h"

namespace regnet {

// A pose of the pair to draw: a method's estimate, a result file's or the
// ground truth, with its errors.
struct PoseEstimate {
  std::string label;
  Rigid3d cam1_from_cam0;
  // The depth of v0 the warp uses (empty = v0's stored depth).
  ImageF depth0;
  MotionErrors motion;
  double reprojection_pct = 0.0;
  bool is_ground_truth = false;
};

// Sets e's DeMoN motion errors and reprojection error (NaN when v0 has no
// depth) against the pair's ground truth.
void FillErrors(const ImagePair& pair, PoseEstimate* e);
// The pair's ground truth as an estimate.
PoseEstimate GroundTruth(const ImagePair& pair);
// An estimate labelled `label`, warping with D0, with its errors.
PoseEstimate EstimateOf(const ImagePair& pair, const std::string& label,
                        const Rigid3d& cam1_from_cam0);

// "label: rot R deg, trans T deg, reproj P %" (the label alone for the ground
// truth).
std::string ErrorText(const PoseEstimate& e);

// The figure: I1, I2, I2 warped with the estimate and its error map, the depth
// used, the error map of the identity start, I2 warped with the comparison and
// its error map. Error maps are coloured over [0, error_max].
// `identity_reprojection_pct` gets the identity start's reprojection error.
Figure QualitativeFigure(const ImagePair& pair, const PoseEstimate& primary,
                         const PoseEstimate& second, double error_max,
                         double* identity_reprojection_pct);
// How the qualitative figure is laid out: four columns of panels of this
// width.
FigureOptions QualitativeFigureOptions(int panel_width);

}  // namespace regnet
