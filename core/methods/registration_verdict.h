#pragma once

#include <memory>
#include <string>

#include "core/methods/registration_method.h"

namespace regnet {

// Thresholds of the ground-truth-free checks on a pair and a registration.
struct VerdictOptions {
  // Width the photometric checks run at (aspect kept, never enlarged).
  int check_width = 320;
  // Degenerate input: either view narrower or shorter than this many pixels.
  int min_image_size = 16;
  // Degenerate input: either view's grey-level standard deviation (grey in
  // [0, 1]) below this: no texture to register.
  double min_grey_stddev = 2.0 / 255.0;
  // Degenerate input (RGB-D mode): fewer v0 pixels with valid depth.
  int min_valid_depth_pixels = 64;
  // A pose is refused when fewer than this fraction of v0's pixels with depth
  // land inside v1.
  double min_overlap = 0.2;
  // A pose is refused when its photometric cost is above this fraction of the
  // unrelated-pixels expectation (RegistrationVerdict::unrelated_cost).
  double max_unrelated_cost_ratio = 0.75;

  void Check() const;
};

// The working size of a photometric check of a width x height view: at most
// check_width wide (never enlarged), the height in proportion and >= 1. The
// verdict's and the composed methods' checks share it.
void CheckSize(int width, int height, int check_width, int* w, int* h);

// "" when the pair can be registered in `mode`, else why not (too small, no
// texture, no valid depth in RGB-D mode). Runs before any method.
std::string DegenerateInputReason(const ImagePair& pair, DepthMode mode,
                                  const VerdictOptions& options);

// The verdict on `result` for `pair`: the method's own termination, then (when
// a depth map of v0 is available: v0's in RGB-D mode, the method's in
// monocular mode) the overlap and photometric checks at the result's pose.
RegistrationVerdict JudgeRegistration(const ImagePair& pair,
                                      const RegistrationResult& result,
                                      DepthMode mode,
                                      const VerdictOptions& options);

// Wraps `method` so that degenerate input fails before any work and every
// result carries its verdict; an untrusted pose is reported as kFailure with
// the reason (the pose itself is left as the method returned it).
std::unique_ptr<RegistrationMethod> WithVerdict(
    std::unique_ptr<RegistrationMethod> method, DepthMode mode,
    const VerdictOptions& options = VerdictOptions());

}  // namespace regnet
