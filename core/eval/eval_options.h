#pragma once

// What one evaluation run does (docs/PROTOCOL.md): the methods, the depth mode,
// the distorted starts per pair and their preset, the budget of every trial,
// the pairs it selects and how it spreads them over threads and shards.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry/pose_distortion.h"
#include "core/methods/registration_method.h"

namespace regnet {

// "rgbd" / "mono".
const char* DepthModeName(DepthMode mode);
DepthMode ParseDepthMode(const std::string& name);

// Creates a method by name; CreateRegistrationMethod unless a test injects
// another.
using MethodFactory = std::function<std::unique_ptr<RegistrationMethod>(
    const std::string& name, const MethodOptions& options)>;

struct EvaluationOptions {
  // Method names (docs/PROTOCOL.md section 4), in report order; at least one,
  // unique.
  std::vector<std::string> methods;
  // rgbd: D0 is given to the methods and used for the reprojection error; mono:
  // the final error uses the depth the method returns (D0 when it returns
  // none).
  DepthMode mode = DepthMode::kRgbd;
  // Distorted starts per pair (docs/PROTOCOL.md: 100). 0 runs the identity
  // start only.
  int num_trials = 100;
  // Bounds of the distorted starts (core/geometry/pose_distortion.h).
  DistortionPreset preset = DistortionPreset::kPaper;
  // LM iterations per pyramid level (the fixed budget of every trial).
  int iterations_per_level = 5;
  // conventional's point budget per pyramid level
  // (MethodOptions::conventional_max_points); 0 = every pixel with depth.
  int conventional_max_points = MethodOptions().conventional_max_points;
  // Seed of the distortions; start k of pair P depends on (seed, P's name, k)
  // only.
  uint64_t seed = 0;
  // Success: final reprojection error strictly below this, in % of the width.
  double success_threshold_pct = 5.0;
  // Working resolution handed to the methods (0 x 0 = the stored resolution).
  int width = 0;
  int height = 0;
  // Model file for the learned methods ("" when none is used).
  std::string model_path;
  // Pairs evaluated at once, each thread with its own method instances.
  int num_jobs = 1;
  // Only pairs whose name matches this shell glob (fnmatch); "" = all.
  std::string pair_glob;
  // This run evaluates item i of the selected (file, pair) list when
  // i % shard_count == shard_index - 1 (1-based k of --shard k/n).
  int shard_index = 1;
  int shard_count = 1;
  // No progress bar.
  bool quiet = false;
  // Empty = CreateRegistrationMethod. Tests inject their own methods here.
  MethodFactory method_factory;

  // Threads each method instance may use (MethodOptions::num_threads).
  int threads_per_method = 1;

  void Check() const;
  // The preset's bounds with this run's seed.
  DistortionOptions Distortion() const;
  // What a method is created with.
  MethodOptions MethodOptionsForRun() const;
};

}  // namespace regnet
