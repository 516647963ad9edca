#pragma once

// The classical peers of docs/PROTOCOL.md section 4: `opencv-rgbd`, `open3d`,
// `sift` and `sift-pnp`. CreateRegistrationMethod (core/registration_method.h)
// creates them by name; these factories also accept ClassicalOptions for tests
// and benchmarks. OpenCV and Open3D types stay inside the .cc files.
//
// Common behaviour:
// - The pair is resized to MethodOptions::width x height first (0 x 0 = stored
//   size): images by area averaging, depth by nearest neighbour, cameras by
//   PinholeCamera::Scaled. The returned pose is metric and frame-independent of
//   the resize (cam1_from_cam0 of the stored views).
// - The libraries put pixel centres at integer coordinates; our cameras put
//   them at +0.5 (camera.h), so their principal point is (cx - 0.5, cy - 0.5).
// - A pair a method cannot register (missing depth, too few matches, the
//   library reporting failure) gives TerminationType::kFailure with a message
//   and the initial pose; Register never throws for such a pair. A returned
//   pose is reported as kConverged (the libraries do not say whether their
//   iteration budget ran out). opencv-rgbd and open3d with iterations_per_level
//   = 0 return the initial pose as kMaxIterations (the libraries refuse a zero
//   budget).
// - summary.time_ms is the wall time of the whole Register call (resize,
//   conversion and the library call).
//
// Per method:
// - opencv-rgbd: cv::rgbd::RgbdOdometry (photometric RGB-D odometry, OpenCV
//   contrib) on grey images with both views' depth (the library warps v1's
//   depth into v0); initial guess = the initial pose; num_levels levels with
//   iterations_per_level iterations each. Its Rt is cam1_from_cam0
//   (dst_p = Rt * src_p with src = v0; checked by
//   tests/core/classical_methods_test).
// - open3d: open3d::pipelines::odometry::ComputeRGBDOdometry with
//   RGBDOdometryJacobianFromHybridTerm, both views' depth, initial guess = the
//   initial pose, the same pyramid budget. Its motion maps source (v0) points
//   into the target (v1) frame: cam1_from_cam0.
// - sift: cv::SIFT on both grey images, brute-force L2 matches with Lowe's
// ratio
//   test, cv::findEssentialMat (RANSAC) on normalised coordinates (each view
//   its own intrinsics) and cv::recoverPose. The translation is a UNIT vector
//   (the direction only); metrics use angles. Its reprojection error with D0 is
//   therefore not meaningful. The initial pose is not used; no depth is needed
//   (runs in mono mode).
// - sift-pnp: the same matches, v0's keypoints lifted with D0 (the depth at the
//   keypoint's pixel, valid ones only), cv::solvePnPRansac with SQPnP into v1's
//   camera (metric pose); a pose that puts its inliers behind v1 is a failure.
//   The initial pose is not used (RANSAC's minimal solver).

#include <memory>

#include "core/methods/registration_method.h"

namespace regnet {

// Tuning of the classical methods. The defaults are the libraries' own where
// they are scale free, and relative to the scene's depth where the library's
// default is in metres of an indoor scene.
struct ClassicalOptions {
  // opencv-rgbd, open3d: pyramid levels (the conventional method's count).
  int num_levels = 4;
  // opencv-rgbd, open3d: a correspondence's depth may differ by at most this
  // fraction of v0's mean valid depth (OpenCV's 0.07 m and Open3D's 0.03 m at
  // about 2 m indoors; Scenes11 and MVS have other units).
  double max_depth_diff_ratio = 0.035;
  // opencv-rgbd: fraction of pixels used (OpenCV's default).
  double max_points_part = 0.07;
  // opencv-rgbd: minimum grey gradient magnitude per level (OpenCV's default).
  double min_gradient_magnitude = 10.0;
  // sift, sift-pnp: Lowe's ratio test threshold.
  double ratio_test = 0.8;
  // sift, sift-pnp: maximum SIFT features per image (0 = all).
  int max_features = 4000;
  // sift: fewer matches (or essential-matrix inliers) than this is a failure.
  int min_matches = 8;
  // sift: RANSAC threshold of findEssentialMat in pixels (converted with the
  // mean focal length to normalised coordinates).
  double essential_threshold_px = 1.0;
  // sift-pnp: fewer lifted matches (or PnP inliers) than this is a failure.
  int min_pnp_points = 6;
  // sift-pnp: RANSAC reprojection threshold in pixels.
  double pnp_threshold_px = 2.0;
  // sift, sift-pnp: RANSAC confidence and iterations.
  double ransac_confidence = 0.999;
  int ransac_iterations = 1000;

  void Check() const;
};

std::unique_ptr<RegistrationMethod> CreateOpenCvRgbdMethod(
    const MethodOptions& options, const ClassicalOptions& classical = {});
std::unique_ptr<RegistrationMethod> CreateOpen3dMethod(
    const MethodOptions& options, const ClassicalOptions& classical = {});
std::unique_ptr<RegistrationMethod> CreateSiftMethod(
    const MethodOptions& options, const ClassicalOptions& classical = {});
std::unique_ptr<RegistrationMethod> CreateSiftPnpMethod(
    const MethodOptions& options, const ClassicalOptions& classical = {});

// Sets the OpenMP thread count of the process (Open3D parallelises with OpenMP
// and offers no setter); no-op when OpenMP is not loaded. Returns whether it
// was.
bool SetOpenMpThreads(int num_threads);

}  // namespace regnet
