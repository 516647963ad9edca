#include "core/eval/eval_trial.h"

#include <chrono>
#include <exception>

#include "core/eval/metrics.h"
#include "core/geometry/pose_distortion.h"
#include "core/util/check.h"

namespace regnet {
namespace {

bool IsFinitePose(const Rigid3d& t) {
  return t.rotation.allFinite() && t.translation.allFinite();
}

// The pair as the methods see it in mono mode: no depth at all.
ImagePair WithoutDepth(const ImagePair& pair) {
  ImagePair stripped = pair;
  stripped.v0.depth = ImageF();
  stripped.v1.depth = ImageF();
  return stripped;
}

// Runs one method from `start`, timing Register(). A method that throws or
// returns a non-finite pose gives the start pose and no depth, with
// termination "exception" / "non_finite_pose".
RegistrationResult RunTrial(RegistrationMethod* method, const ImagePair& input,
                            const Rigid3d& start, TrialRecord* r) {
  RegistrationResult result;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    result = method->Register(input, start);
    r->termination = TerminationTypeName(result.summary.termination);
    if (!result.stages.empty()) {
      r->kept_stage = result.kept_stage < 0
                          ? std::string("init")
                          : result.stages[result.kept_stage].method;
    }
  } catch (const std::exception&) {
    // The contract says methods never throw for a pair; record it as a
    // failure.
    result = RegistrationResult();
    result.cam1_from_cam0 = start;
    r->termination = "exception";
  }
  const auto t1 = std::chrono::steady_clock::now();
  r->time_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  if (!IsFinitePose(result.cam1_from_cam0)) {
    result.cam1_from_cam0 = start;
    result.depth0 = ImageF();
    r->termination = "non_finite_pose";
  }
  return result;
}

// The errors of a trial's result against the pair's ground truth.
void ScoreTrial(const ImagePair& pair, const RegistrationResult& result,
                DepthMode mode, TrialRecord* r) {
  const Rigid3d gt = pair.cam1_from_cam0();
  r->cam1_from_cam0 = result.cam1_from_cam0;
  if (r->trial == kIdentityTrial) r->gt_cam1_from_cam0 = gt;
  const MotionErrors motion = ComputeMotionErrors(gt, result.cam1_from_cam0);
  r->rotation_error_deg = motion.rotation_deg;
  r->translation_error_deg = motion.translation_deg;
  const bool own_depth = mode == DepthMode::kMono && !result.depth0.empty();
  if (own_depth) {
    REGNET_CHECK(result.depth0.width() == pair.v0.depth.width() &&
                 result.depth0.height() == pair.v0.depth.height())
        << "method " << r->method << " returned a " << result.depth0.width()
        << "x" << result.depth0.height() << " depth for pair '" << pair.name
        << "', expected v0's " << pair.v0.depth.width() << "x"
        << pair.v0.depth.height();
  }
  r->final_error_pct = ReprojectionErrorPercent(
      pair, result.cam1_from_cam0, own_depth ? result.depth0 : ImageF());
  // DeMoN depth errors where the method predicted depth (docs/PROTOCOL.md
  // section 2; identity start only). In RGB-D mode the depth a method returns
  // is the given D0, and its "errors" would only measure the translation
  // scale.
  if (r->trial == kIdentityTrial && own_depth) {
    const double tn_gt = gt.translation.norm();
    const double tn_pred = result.cam1_from_cam0.translation.norm();
    if (tn_gt > 0 && tn_pred > 0) {
      const DepthErrors d =
          ComputeDepthErrors(pair.v0.depth, result.depth0, tn_gt, tn_pred);
      r->depth_l1_inv = d.l1_inv;
      r->depth_sc_inv = d.sc_inv;
      r->depth_l1_rel = d.l1_rel;
      // The depth before the refinement at the same pose scale, so that the
      // difference of the two is the refinement's (Eq. 9) alone.
      if (result.initial_depth0.width() == pair.v0.depth.width() &&
          result.initial_depth0.height() == pair.v0.depth.height()) {
        const DepthErrors i = ComputeDepthErrors(
            pair.v0.depth, result.initial_depth0, tn_gt, tn_pred);
        r->initial_depth_l1_inv = i.l1_inv;
        r->initial_depth_sc_inv = i.sc_inv;
        r->initial_depth_l1_rel = i.l1_rel;
      }
    }
  }
}

}  // namespace

Rigid3d TrialStart(const ImagePair& pair, const EvaluationOptions& options,
                   int trial) {
  REGNET_CHECK(trial >= 0) << "trial index must be >= 0, got " << trial;
  return DistortedPose(pair.cam1_from_cam0(), MeanValidDepth(pair.v0.depth),
                       options.Distortion(), pair.name, trial);
}

std::vector<TrialRecord> EvaluatePair(
    const ImagePair& pair, const std::string& file_label,
    const EvaluationOptions& options,
    const std::vector<RegistrationMethod*>& methods) {
  REGNET_CHECK(methods.size() == options.methods.size())
      << "evaluation of pair '" << pair.name << "': " << methods.size()
      << " method instances for " << options.methods.size() << " methods";
  REGNET_CHECK(!pair.v0.depth.empty())
      << "evaluation of pair '" << pair.name << "' of " << file_label
      << ": v0 has no depth (the reprojection error needs D0)";

  // The same starts and initial errors for every method.
  std::vector<int> trials = {kIdentityTrial};
  std::vector<Rigid3d> starts = {Rigid3d::Identity()};
  for (int k = 0; k < options.num_trials; ++k) {
    trials.push_back(k);
    starts.push_back(TrialStart(pair, options, k));
  }
  std::vector<double> initial(starts.size());
  for (size_t i = 0; i < starts.size(); ++i) {
    initial[i] = ReprojectionErrorPercent(pair, starts[i]);
  }

  ImagePair stripped;
  const ImagePair* input = &pair;
  if (options.mode == DepthMode::kMono) {
    stripped = WithoutDepth(pair);
    input = &stripped;
  }

  std::vector<TrialRecord> records;
  records.reserve(methods.size() * starts.size());
  for (size_t m = 0; m < methods.size(); ++m) {
    for (size_t i = 0; i < starts.size(); ++i) {
      TrialRecord r;
      r.method = options.methods[m];
      r.file = file_label;
      r.pair = pair.name;
      r.trial = trials[i];
      r.initial_error_pct = initial[i];
      const RegistrationResult result =
          RunTrial(methods[m], *input, starts[i], &r);
      ScoreTrial(pair, result, options.mode, &r);
      records.push_back(std::move(r));
    }
  }
  return records;
}

}  // namespace regnet
