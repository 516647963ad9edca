#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "loaders/io/dataset.h"

namespace regnet {

// Opens a sequence of the TUM RGB-D benchmark (Sturm et al., IROS 2012) in the
// benchmark's own directory layout:
//
//   DIR/rgb.txt      "timestamp filename" per colour image ('#': comment)
//   DIR/depth.txt    "timestamp filename" per 16-bit depth PNG (metres =
//                    value / 5000, 0 = invalid)
//   DIR/groundtruth.txt  "timestamp tx ty tz qx qy qz qw": world_from_cam
//
// Each rgb frame gets the depth map with the nearest timestamp if that is
// within 20 ms, else an all-invalid depth (zeros of the image size). Its pose
// is the ground truth interpolated at the rgb timestamp (linear in translation,
// slerp in rotation). Frames whose timestamp lies outside the ground-truth span
// are DROPPED (real sequences often start recording images before the motion
// capture); an explicit pair naming such a frame is an error. The timestamps of
// each file must increase strictly from line to line.
//
// Pairs: frame i with frame i + options.tum_stride among the kept frames, or
// the explicit "t0:t1,t0:t1" list of options.tum_pairs (rgb timestamps, matched
// to the nearest rgb frame within 1 ms). Pair names are "<t0>_<t1>" with the
// timestamps spelled as in rgb.txt.
//
// Intrinsics: TumCamera(dir, options.tum_intrinsics). All file and line errors
// throw regnet::Error naming the file, the line number and what was expected.
std::unique_ptr<PairDataset> OpenTumDataset(const std::string& dir,
                                            const DatasetOptions& options = {});

// One pose of a trajectory in the benchmark's format, a line "timestamp tx ty
// tz qx qy qz qw" giving world_from_cam (the camera's position and orientation
// in the world): groundtruth.txt, and the estimated trajectories the
// benchmark's tools (evaluate_ate.py, evaluate_rpe.py) read.
struct TumPose {
  // The timestamp as spelled in the file, and its value in seconds.
  std::string timestamp;
  double time = 0.0;
  Rigid3d world_from_cam;
};

// Reads a trajectory file ('#' lines are comments; timestamps must increase
// strictly; quaternions must have unit norm within 1e-2 and are normalised).
// Throws regnet::Error naming the file, the line and what was expected.
std::vector<TumPose> ReadTumTrajectory(const std::string& path);

// Writes `poses` as a trajectory file (a '#' comment line, then one pose per
// line with 9 decimals, qw >= 0), atomically. Timestamps are written as
// spelled in TumPose::timestamp.
void WriteTumTrajectory(const std::vector<TumPose>& poses,
                        const std::string& path);

// The pinhole camera of a TUM sequence, in this project's continuous pixel
// coordinates (pixel centres at x + 0.5). TUM and ROS publish principal points
// in pixel-index coordinates (centre of pixel 0 at 0), so 0.5 is added to cx
// and cy -- also to the values of `intrinsics`, which are read as TUM publishes
// them.
//
// `intrinsics` is "fx,fy,cx,cy"; when empty the default comes from the
// innermost path component of `dir` naming a camera ("fr1" or "freiburg1",
// 2, 3, any case):
//   fr1, fr2: 525 525 319.5 239.5, the ROS default that the benchmark
//     recommends for its pre-registered depth. The per-camera calibrations
//     (fr1 517.3 516.5 318.6 255.3, fr2 520.9 521.0 325.1 249.7) come with
//     strong radial distortion that a pinhole camera without undistortion
//     does not model, and the depth was registered to the colour image with
//     the factory parameters. Measured on tum_fr1_xyz: warping v0 into v1 with
//     the ground truth gives a lower photometric error with 525 than with
//     517.3 (docs/DATA_FORMATS.md).
//   fr3: 535.4 539.2 320.1 247.6 (the fr3 images are already undistorted).
// Throws regnet::Error when `intrinsics` is malformed or no default applies.
PinholeCamera TumCamera(const std::string& dir, const std::string& intrinsics);

}  // namespace regnet
