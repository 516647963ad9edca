#pragma once

// Distorted starting poses of the convergence study (docs/PROTOCOL.md section
// 3) and of training (the paper's "random disturbance": each axis rotated by
// -10..10 deg and a translation of 10 % of the average depth).
//
// Definition used everywhere (written once here):
//   T_init = Delta * T_gt,   Delta = [exp(phi) | rho]   (x -> exp(phi) x + rho)
// with T = cam1_from_cam0, so the perturbation acts in v1's camera frame (a
// left perturbation, as the solver's T <- exp(delta) T). Delta is the SE3 exp
// of xi = (V(phi)^-1 rho, phi); it is parametrised by rho directly so that the
// translation offset has exactly the sampled norm.
//   phi = (ax, ay, az): a rotation vector whose three components ("angles about
//   x,
//         y and z") are each uniform in [-a, a]; exp(phi) = AngleAxis(|phi|,
//         phi/|phi|). (So the total angle is at most sqrt(3) a.)
//   rho = s * u: u uniform on the unit sphere, s uniform in [0, b * mean(D0)],
//         mean(D0) = the mean of v0's valid depth (MeanValidDepth).
// Random numbers come from std::mt19937_64 through this file's own uniform and
// sphere sampling (not <random>'s distributions, whose output is implementation
// defined), so a seed gives the same poses on every platform.
//
// Seeds: trial k of pair p uses the generator seeded with TrialSeed(seed, p, k)
// (a SplitMix64 mix of the run's seed, a 64-bit FNV-1a hash of the pair name
// and k). Every method therefore sees the same trials, independent of pair
// order, sharding and threads.

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>

#include "core/geometry/image.h"
#include "core/geometry/rigid3.h"

namespace regnet {

// The distortion presets of docs/PROTOCOL.md section 3.
enum class DistortionPreset {
  kPaper,  // a = 10 deg per axis, b = 0.1 (the paper's training distortion)
  kWide,   // a = 20 deg per axis, b = 0.25
};
// "paper" or "wide".
const char* DistortionPresetName(DistortionPreset preset);
// "paper" or "wide"; throws regnet::Error otherwise.
DistortionPreset ParseDistortionPreset(const std::string& name);

struct DistortionOptions {
  // a: bound of each rotation-vector component, in degrees (the default is the
  // `paper` preset).
  double max_rotation_deg = 10.0;
  // b: bound of the translation norm as a fraction of mean(D0) (the default is
  // the `paper` preset).
  double max_translation_ratio = 0.1;
  // Run seed; see TrialSeed. Reported with every result.
  uint64_t seed = 0;

  // The bounds of `preset` with `seed`.
  static DistortionOptions Preset(DistortionPreset preset, uint64_t seed = 0);
  static DistortionOptions Paper(uint64_t seed = 0);
  static DistortionOptions Wide(uint64_t seed = 0);
  // Parses "paper", "wide", "paper,SEED", "wide,SEED" or "A_DEG,B[,SEED]" (as
  // after `--init distorted:`); SEED defaults to 0. Throws regnet::Error on bad
  // text.
  static DistortionOptions Parse(const std::string& text);
  // "a=10deg b=0.1 seed=0", for reports.
  std::string ToString() const;

  // 0 <= a <= 180, 0 <= b, finite.
  void Check() const;
};

// The seed of trial `trial` of pair `pair_name` under run seed `seed`.
uint64_t TrialSeed(uint64_t seed, const std::string& pair_name, int trial);

// Uniform in [0, 1) from 53 bits of one draw (platform independent).
double UniformUnit(std::mt19937_64& rng);

// One Delta as defined above with rotation bound `max_rotation_deg` and
// translation norm bound `max_translation` (absolute, in depth units).
Rigid3d SampleDistortion(double max_rotation_deg, double max_translation,
                         std::mt19937_64& rng);

// Mean of the finite, > 0 values of a depth map; 0 when there are none.
double MeanValidDepth(const ImageF& depth);

// T_init = Delta * cam1_from_cam0_gt for trial `trial` of pair `pair_name`,
// with max_translation = options.max_translation_ratio * mean_depth.
// Deterministic.
Rigid3d DistortedPose(const Rigid3d& cam1_from_cam0_gt, double mean_depth,
                      const DistortionOptions& options,
                      const std::string& pair_name, int trial);

}  // namespace regnet
