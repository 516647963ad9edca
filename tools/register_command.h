#pragma once

#include <string>
#include <vector>

#include "core/geometry/pose_distortion.h"
#include "core/methods/registration_method.h"
#include "loaders/io/dataset.h"
#include "loaders/io/tum_dataset.h"

namespace regnet {

// A starting pose as --init names it (`regnet register`, `regnet landscape`).
struct InitSpec {
  // False: the identity.
  bool distorted = false;
  // The distortion of the ground truth when `distorted`.
  DistortionOptions distortion;
};

// "identity" or "distorted:A_DEG,B,SEED" (also distorted:paper[,SEED] and
// distorted:wide[,SEED]); throws regnet::Error for anything else.
InitSpec ParseInit(const std::string& text);

// The starting pose of `pair` under `spec`: the identity, or trial 0 of
// `regnet eval`'s distorted starts of the pair.
Rigid3d InitialPose(const ImagePair& pair, const InitSpec& spec);

// `regnet register DATA --method M`: one method on the pairs of a dataset.
struct RegisterCommandOptions {
  // The dataset: a DeMoN .h5 file, a TUM RGB-D directory or a converted
  // directory.
  std::string data;
  // Registration method (--method), one of RegistrationMethodNames().
  std::string method;
  // Only these pairs, by name and in this order (--pair, repeatable); empty =
  // every pair.
  std::vector<std::string> pairs;
  // Initial pose (--init): "identity" or "distorted:A_DEG,B,SEED" (also
  // distorted:paper[,SEED] and distorted:wide[,SEED]); trial 0 of
  // `regnet eval`'s trials.
  std::string init = "identity";
  // Working resolution "WxH" (--size); "" = the stored size.
  std::string size;
  // Input mode (--mode): rgbd (D0 given) or mono (no depth at all).
  std::string mode = "rgbd";
  // The method's model file (--model), iterations per level (--iters), point
  // budget (--max-points) and threads (--threads). Its size and mode come from
  // `size` and `mode`.
  MethodOptions method_options;
  // Also write the trajectory chained from the pair motions to this file in
  // the TUM benchmark's format (--trajectory; "" = no). The pairs must chain
  // consecutive frames of a sequence (a TUM sequence with --tum-stride 1).
  std::string trajectory;
  // Print JSON instead of the table (--json).
  bool json = false;
  // No progress bar (--quiet).
  bool quiet = false;
  // How TUM sequences are paired (--tum-*).
  DatasetOptions dataset;

  void Check() const;
};

// Registers the pairs and prints, per pair, the DeMoN errors and the
// reprojection error of the initial and the estimated pose, then the totals
// (or the JSON document `regnet register --help` describes), on stdout. With
// options.trajectory, also writes the ChainedTrajectory there.
void RegisterCommand(const RegisterCommandOptions& options);

// One registered pair of a sequence: its name "<t0>_<t1>", the estimated
// cam1_from_cam0 and v0's ground-truth pose.
struct SequencePairEstimate {
  std::string name;
  Rigid3d cam1_from_cam0;
  Rigid3d world_from_cam0_gt;
};

// The trajectory of a chain of pairs (in any order) as TUM poses, one per
// frame: the first frame at its ground-truth pose, every next one moved by the
// inverse of its pair's estimate (core/geometry/trajectory.h), so the
// trajectory lies in the ground truth's world frame. Throws regnet::Error when
// the pairs do not chain consecutive frames.
std::vector<TumPose> ChainedTrajectory(
    const std::vector<SequencePairEstimate>& pairs);

}  // namespace regnet
