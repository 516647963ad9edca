#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/geometry/image.h"
#include "core/geometry/image_pair.h"
#include "core/geometry/rigid3.h"
#include "core/solver/registration_summary.h"

namespace regnet {

// Input modes of docs/PROTOCOL.md section 4.
enum class DepthMode {
  kRgbd,  // v0's depth D0 is given to the method
  kMono,  // no depth given: learned methods predict it, RGB-D ones cannot run
};

// What every registration method is configured with. Fields that a method does
// not use are ignored by it.
struct MethodOptions {
  // Input mode; see DepthMode.
  DepthMode mode = DepthMode::kRgbd;
  // LM iterations per pyramid level (docs/PROTOCOL.md: 5 by default).
  int iterations_per_level = 5;
  // Working resolution; pairs are resized to it before registration. 0 = keep
  // the stored resolution (learned methods always use their model's input
  // size).
  int width = 0;
  int height = 0;
  // Model file for the learned methods (regnet, regnet-nj, learned-feature).
  std::string model_path;
  // Number of CPU threads a method may use (LibTorch intra-op, OpenCV).
  int num_threads = 1;
  // conventional: at most about this many points per pyramid level, the pixel
  // of largest gradient of each block (RegistrationOptions::
  // max_points_per_level); 0 = every pixel with depth.
  int conventional_max_points = 20000;

  void Check() const;
};

// One stage of a composed method "A+B" (core/methods/composed_method.h).
struct StageResult {
  // The stage's method name, e.g. "sift-pnp".
  std::string method;
  // Where the stage started: "init" (the caller's initial pose) or the name of
  // the stage whose pose it started from.
  std::string start;
  // The stage's own pose and summary.
  Rigid3d cam1_from_cam0;
  RegistrationSummary summary;
  // The ground-truth-free check the composition chooses by: the photometric
  // cost (mean squared grey residual) at the stage's pose and its valid pixel
  // count; check_valid = false when it could not be evaluated.
  bool check_valid = false;
  double check_cost = 0.0;
  int check_num_valid = 0;
};

// Whether a registration's pose is trusted, decided only from what a user has
// (core/methods/registration_verdict.h): never the ground truth.
struct RegistrationVerdict {
  // False when the input was degenerate, the method failed, or a check below
  // refused the pose.
  bool trusted = false;
  // Why the pose is not trusted ("" when trusted).
  std::string reason;
  // True when the photometric checks ran (RGB-D mode, or a method that
  // returned a depth map); without them only the method's own word counts.
  bool checked = false;
  // Mean squared grey residual of v0 warped into v1 at the pose, and the same
  // expectation for unrelated pixels (var(v0) + var(v1) + mean difference^2):
  // their ratio is near 1 when the views do not overlap at that pose.
  double cost = 0.0;
  double unrelated_cost = 0.0;
  // Fraction of v0's pixels with depth that land inside v1 at the pose.
  double overlap = 0.0;
};

// The outcome of registering one pair.
struct RegistrationResult {
  // The estimated motion of the pair, in the pair's own (stored) camera frames.
  Rigid3d cam1_from_cam0;
  // The depth of v0 the method used or refined, at the stored resolution of v0
  // (camera z, 0 = invalid). Empty when the method uses no dense depth.
  ImageF depth0;
  // The depth of v0 that entered a joint refinement of depth and pose (the
  // learned methods in mono mode: the depth-basis network's initial depth
  // ReLU(w0^T B), paper Eq. 6, before the LM refines w with the pose, Eq. 9),
  // at v0's stored resolution. Empty when the method refines no depth (then
  // depth0 is the depth it used throughout).
  ImageF initial_depth0;
  RegistrationSummary summary;
  // True when the translation is only a direction (|t| = 1, e.g. `sift`'s
  // essential matrix): its scale is unknown.
  bool translation_up_to_scale = false;
  // Composed methods only: every stage in order, and the index of the stage
  // whose pose is the result (-1 = the caller's initial pose was kept).
  std::vector<StageResult> stages;
  int kept_stage = -1;
  // The verdict on the pose (filled by every method CreateRegistrationMethod
  // makes; a kFailure summary when not trusted).
  RegistrationVerdict verdict;
};

// One registration method, named as in docs/PROTOCOL.md section 4. Instances
// are not thread-safe; create one per thread.
class RegistrationMethod {
 public:
  virtual ~RegistrationMethod() = default;

  virtual std::string Name() const = 0;
  // True when the method cannot run without v0's depth (the classical RGB-D
  // ones).
  virtual bool RequiresDepth() const = 0;
  // Registers v0 to v1 starting from cam1_from_cam0_init. Never throws for a
  // pair it cannot register: the summary says kFailure and the pose is the
  // initial one.
  virtual RegistrationResult Register(const ImagePair& pair,
                                      const Rigid3d& cam1_from_cam0_init) = 0;
};

// The names of the single methods, in docs/PROTOCOL.md order.
// CreateRegistrationMethod also accepts compositions of them, "A+B" (run A,
// then B from A's pose; core/methods/composed_method.h).
std::vector<std::string> RegistrationMethodNames();

// Creates the named method, wrapped so that degenerate input fails before any
// work and every result carries its verdict (WithVerdict in
// core/methods/registration_verdict.h); throws regnet::Error for an unknown
// name or options it cannot satisfy (a learned method without a model file, an
// RGB-D method in mono mode).
std::unique_ptr<RegistrationMethod> CreateRegistrationMethod(
    const std::string& name, const MethodOptions& options);

}  // namespace regnet
