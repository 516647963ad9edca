#pragma once

// The trials of one pair (docs/PROTOCOL.md sections 1-3): every method from
// the identity start and from the N distorted starts, each trial scored by
// DeMoN's motion (and depth) errors and the reprojection error in % of the
// width.

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/eval/eval_options.h"
#include "core/geometry/image_pair.h"
#include "core/geometry/rigid3.h"
#include "core/methods/registration_method.h"

namespace regnet {

// Index of the identity start in TrialRecord::trial.
constexpr int kIdentityTrial = -1;

// One run of one method from one start on one pair.
struct TrialRecord {
  std::string method;
  // Label of the data file (its file name without extension) and the pair's
  // name.
  std::string file;
  std::string pair;
  // kIdentityTrial ("identity" in the reports) or the distorted start 0..N-1.
  int trial = kIdentityTrial;
  // Reprojection errors in % of the image width (docs/PROTOCOL.md section 3);
  // +inf when the pose is not finite or no pixel is valid (stored as null in
  // JSON).
  double initial_error_pct = 0.0;
  double final_error_pct = 0.0;
  // DeMoN motion errors of the final pose (docs/PROTOCOL.md section 1).
  double rotation_error_deg = 0.0;
  double translation_error_deg = 0.0;
  // Wall time of Register(), ms.
  double time_ms = 0.0;
  // TerminationTypeName of the method's summary, or "exception" when it threw.
  // "failure" also when the registration's verdict did not trust the pose
  // (core/methods/registration_verdict.h).
  std::string termination;
  // Composed methods (A+B): the stage whose pose is the result ("init" when
  // the start pose was kept); "" for single methods.
  std::string kept_stage;
  // DeMoN depth errors of the depth the method returned (identity start only;
  // NaN when the method returned no depth).
  double depth_l1_inv = std::numeric_limits<double>::quiet_NaN();
  double depth_sc_inv = std::numeric_limits<double>::quiet_NaN();
  double depth_l1_rel = std::numeric_limits<double>::quiet_NaN();
  // The same errors of the depth that entered the method's joint refinement
  // of depth and pose (RegistrationResult::initial_depth0, at the scale of the
  // final pose's translation like the refined depth; NaN when the method
  // refined no depth).
  double initial_depth_l1_inv = std::numeric_limits<double>::quiet_NaN();
  double initial_depth_sc_inv = std::numeric_limits<double>::quiet_NaN();
  double initial_depth_l1_rel = std::numeric_limits<double>::quiet_NaN();
  // The final pose (cam1_from_cam0), so a trial can be replayed or drawn.
  Rigid3d cam1_from_cam0;
  // The pair's ground-truth motion (cam1_from_cam0), kept with the identity
  // trial for the trajectory errors (docs/PROTOCOL.md section 6); nullopt in
  // the distorted trials and in pair files written without it.
  std::optional<Rigid3d> gt_cam1_from_cam0;
};

// The starting pose of distorted trial `trial` (0-based) of a pair:
// DistortedPose (core/geometry/pose_distortion.h) of the ground truth with
// mean(D0) of v0, the preset and the seed: it depends on (seed, pair.name,
// trial) only, never on the pair's position, the shard, the thread or the
// method.
Rigid3d TrialStart(const ImagePair& pair, const EvaluationOptions& options,
                   int trial);

// Runs every method from the identity start and from the N distorted starts on
// one pair. `methods` are in options.methods order. Records are ordered by
// method, then trial (identity first). In mono mode the methods get the pair
// without depth (both views); the reprojection error then uses the depth a
// method returns (D0 when it returns none). Initial errors always use D0. A
// method that throws or returns a non-finite pose is recorded with the start
// pose and termination "exception" / "non_finite_pose".
std::vector<TrialRecord> EvaluatePair(
    const ImagePair& pair, const std::string& file_label,
    const EvaluationOptions& options,
    const std::vector<RegistrationMethod*>& methods);

}  // namespace regnet
