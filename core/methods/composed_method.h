#pragma once

#include <memory>
#include <string>

#include "core/methods/registration_method.h"

namespace regnet {

// Options of a composed method "A+B".
struct ComposedMethodOptions {
  // Input mode of the pair (as MethodOptions::mode). In RGB-D mode the check
  // below warps with v0's depth; in monocular mode with the depth a stage
  // returned (RegistrationResult::depth0), or there is no check.
  DepthMode mode = DepthMode::kRgbd;
  // Width of the images the photometric check is evaluated at (the pair is
  // resized keeping its aspect ratio; never enlarged).
  int check_width = 320;
  // A pose is eligible only when its check has at least this fraction of the
  // valid pixels of the other candidate: a pose that moves most of v0 out of
  // v1 must not win on a mean over few pixels.
  double min_valid_ratio = 0.5;
  // One pose replaces another only when its photometric cost is at least this
  // fraction lower: near the solution the cost's minimum and the true pose
  // differ by more than a feature method's error, so a refinement that barely
  // lowers the cost is not evidence that it moved towards the truth.
  double min_improvement = 0.3;
  // B's pose replaces a trusted A's only when it moves v0's pixels (with
  // depth) by at most this mean displacement, in % of the width, from A's
  // projections: a refinement stays in A's basin.
  double max_refinement_percent = 2.0;

  void Check() const;
};

// "A+B": runs A from the caller's initial pose, then B from A's pose, and
// keeps the better of B's start and B's end. Feature methods (A) give a coarse
// pose from any start and direct methods (B) refine it precisely inside their
// basin; each guards against the other's failure with what a user has:
// - A's pose is B's start unless A failed or the initial pose's photometric
//   cost is clearly (min_improvement) below A's: then B starts from the
//   initial pose, as B alone would;
// - B's pose replaces A's only when B succeeded, stayed in A's basin
//   (max_refinement_percent) and its photometric cost is clearly below A's;
//   when B started from the initial pose its success is kept unless clearly
//   worse than the initial pose.
// The photometric cost is the variance of the grey-level residual of v0
// warped into v1 on the pixels valid at both poses compared (the conventional
// problem, one level at check_width), never the ground truth. The result's
// stages record both stages' poses, summaries and checks, and kept_stage says
// whose pose it is (-1: the initial pose). The result's depth0 and
// initial_depth0 come from one stage: the kept stage B when it returned a
// depth, else A.
class ComposedMethod : public RegistrationMethod {
 public:
  ComposedMethod(std::unique_ptr<RegistrationMethod> first,
                 std::unique_ptr<RegistrationMethod> second,
                 const ComposedMethodOptions& options);

  std::string Name() const override;
  bool RequiresDepth() const override;
  RegistrationResult Register(const ImagePair& pair,
                              const Rigid3d& cam1_from_cam0_init) override;

 private:
  std::unique_ptr<RegistrationMethod> first_;
  std::unique_ptr<RegistrationMethod> second_;
  ComposedMethodOptions options_;
};

// True when `name` is a composition "A+B".
bool IsComposedMethodName(const std::string& name);

// Creates "A+B" from two single method names with the same options; throws
// regnet::Error for a malformed name (empty part, more than two stages) or a
// stage CreateRegistrationMethod refuses.
std::unique_ptr<RegistrationMethod> CreateComposedMethod(
    const std::string& name, const MethodOptions& options);

}  // namespace regnet
