#pragma once

// Evaluation metrics exactly as docs/PROTOCOL.md defines them:
// section 1 (DeMoN motion errors), section 2 (DeMoN depth errors), section 3
// (reprojection error in % of the image width) and section 6 (the relative pose
// error of a trajectory). Torch-free; Eigen only.

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "core/geometry/image.h"
#include "core/geometry/image_pair.h"
#include "core/geometry/rigid3.h"

namespace regnet {

// PROTOCOL 1: the angle of R_gt^T * R_pred in degrees,
// acos(clamp((trace - 1) / 2, -1, 1)); in [0, 180].
double RotationErrorDeg(const Eigen::Matrix3d& r_gt,
                        const Eigen::Matrix3d& r_pred);

// PROTOCOL 1: the angle between the translation directions in degrees,
// acos(clamp(t_gt/|t_gt| . t_pred/|t_pred|, -1, 1)). As in DeMoN's code, a
// vector with norm < 1e-6 is not normalised (so a zero prediction scores 90
// deg). DeMoN applies the rule to the prediction only; here it also guards a
// zero ground truth (then the error is 90 deg instead of NaN).
double TranslationErrorDeg(const Eigen::Vector3d& t_gt,
                           const Eigen::Vector3d& t_pred);

// Both DeMoN motion errors of one pair.
struct MotionErrors {
  double rotation_deg = 0.0;     // RotationErrorDeg
  double translation_deg = 0.0;  // TranslationErrorDeg
};
// The errors of cam1_from_cam0_pred against cam1_from_cam0_gt.
MotionErrors ComputeMotionErrors(const Rigid3d& cam1_from_cam0_gt,
                                 const Rigid3d& cam1_from_cam0_pred);

// PROTOCOL 2: DeMoN depth errors. NaN (and num_valid = 0) when no pixel is
// valid.
struct DepthErrors {
  double l1_inv = 0.0;  // mean |1/z_pred - 1/z_gt|
  double sc_inv =
      0.0;  // sqrt(mean d^2 - (mean d)^2), d = log z_pred - log z_gt
  double l1_rel = 0.0;  // mean |z_pred - z_gt| / z_gt
  int num_valid = 0;    // pixels finite and > 0 in both maps
};

// PROTOCOL 2. depth_gt and depth_pred are camera-z maps of the same size
// (throws regnet::Error otherwise). Both are first brought to the scale where
// |t| = 1: depth_gt is divided by translation_norm_gt and depth_pred by
// translation_norm_pred (pass 1 for a map that is already at that scale). Norms
// must be > 0. sc-inv is scale invariant; L1-inv and L1-rel are not.
DepthErrors ComputeDepthErrors(const ImageF& depth_gt, const ImageF& depth_pred,
                               double translation_norm_gt,
                               double translation_norm_pred);

// PROTOCOL 3: reprojection error of a pose with a depth map.
struct ReprojectionError {
  // Mean |tau(x, T, D) - tau(x, T_gt, D0)| over the valid pixels, in pixels of
  // v0's stored image; +inf when a valid pixel lies behind v1 under T (its
  // projection is undefined, so the pose cannot be a success); NaN when
  // num_valid = 0.
  double mean_pixels = 0.0;
  // mean_pixels / v0's image width * 100.
  double percent = 0.0;
  // Valid pixels: D0 finite and > 0, D finite and > 0, and the ground-truth
  // point in front of v1 (z > 0; points behind v1 are not seen by it).
  int num_valid = 0;
  // Valid pixels whose point lies behind v1 (z <= 0) under T.
  int num_behind = 0;
};

// PROTOCOL 3. tau(x, T, D) projects the centre of v0's pixel x (at continuous
// (x + 0.5, y + 0.5)) with depth D(x) through v0's camera, moves it by T
// (cam1_from_cam0) and projects it with v1's camera. The reference is the
// pair's ground truth cam1_from_cam0() with D0 = pair.v0.depth. `depth0` is the
// depth the method used (same size as v0's image, e.g.
// RegistrationResult::depth0); empty = D0 (RGB-D mode). Throws regnet::Error
// when v0 has no depth or depth0 has the wrong size.
ReprojectionError ComputeReprojectionError(const ImagePair& pair,
                                           const Rigid3d& cam1_from_cam0,
                                           const ImageF& depth0 = ImageF());

// ComputeReprojectionError(...).percent.
double ReprojectionErrorPercent(const ImagePair& pair,
                                const Rigid3d& cam1_from_cam0,
                                const ImageF& depth0 = ImageF());

// PROTOCOL 6: the relative pose error of a trajectory (Sturm et al., "A
// Benchmark for the Evaluation of RGB-D SLAM Systems", IROS 2012, eq. 1-2):
//   E_i = (Q_i^-1 Q_{i+delta})^-1 (P_i^-1 P_{i+delta}),  i = 0 .. n-1-delta,
// Q the ground truth and P the estimate, both world_from_cam, one pose per
// frame, delta in frames.
struct RelativePoseError {
  // The frame delta and the number m = n - delta of E_i.
  int delta = 1;
  int num_pairs = 0;
  // sqrt(mean |trans(E_i)|^2), in the trajectory's units (m for TUM); NaN when
  // m = 0.
  double translation_rmse = std::numeric_limits<double>::quiet_NaN();
  // sqrt(mean angle(E_i)^2) in degrees: the rotation angle of rot(E_i), which
  // the benchmark's evaluate_rpe.py takes as acos((trace - 1) / 2) and this
  // code through the rotation's logarithm (the same angle, exact near 0); NaN
  // when m = 0.
  double rotation_rmse_deg = std::numeric_limits<double>::quiet_NaN();
};

// PROTOCOL 6. Both trajectories have one pose per frame, in the same order
// (throws regnet::Error otherwise, or when delta < 1).
RelativePoseError ComputeRelativePoseError(
    const std::vector<Rigid3d>& gt_world_from_cam,
    const std::vector<Rigid3d>& est_world_from_cam, int delta = 1);

// PROTOCOL 3 of one pair at many poses (a landscape's basin scores millions of
// point projections): v0's valid pixels are back-projected with the method's
// depth and their ground-truth projections computed once; each pose then
// costs one transform and one projection per pixel. Gives exactly
// ComputeReprojectionError's values (the same double operations in the same
// pixel order).
class ReprojectionErrorEvaluator {
 public:
  // The pair and depth0 as ComputeReprojectionError takes them (throws
  // regnet::Error in the same cases).
  explicit ReprojectionErrorEvaluator(const ImagePair& pair,
                                      const ImageF& depth0 = ImageF());

  ReprojectionError Compute(const Rigid3d& cam1_from_cam0) const;
  // The errors at every pose, threaded over the poses (values independent of
  // num_threads).
  std::vector<ReprojectionError> Compute(
      const std::vector<Rigid3d>& cam1_from_cam0, int num_threads) const;
  // The percent of every pose.
  std::vector<double> Percent(const std::vector<Rigid3d>& cam1_from_cam0,
                              int num_threads) const;

 private:
  // Per valid pixel, structure of arrays: X = K0^-1 (x + 0.5, y + 0.5, 1) * D
  // in cam0 and the ground truth's projection (u, v) in v1.
  std::vector<double> x_, y_, z_, u_, v_;
  PinholeCamera camera1_;
  int width0_ = 0;
};

// PROTOCOL 3: success means a final reprojection error < 5 % of the width.
constexpr double kSuccessReprojectionPercent = 5.0;

}  // namespace regnet
