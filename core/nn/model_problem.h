#pragma once

// The feature-metric direct problem of a RegNet model on one RGB-D pair,
// evaluated at arbitrary poses: the torch-free counterpart of
// PhotometricProblem for energy landscapes of learned features and for the
// learned Jacobian. Built once per pair (the networks run once), then the cost,
// the Gauss-Newton quantities and the LM step at any batch of poses, with the
// numerical Jacobian (Eq. 5 + 7) or the JPN's (Sec. 3.3) at level 0.
//
// The levels are exactly the ones the learned methods solve (RunPipeline in
// core/regnet_model_torch.h): the pair resized to the model's input size
// (MakePairBatch), FLN features of both images at level l = input / 2^(5 - l),
// intrinsics scaled to each level, v0's depth resized to each level with
// valid-weighted averaging (ResizeMap). RGB-D only: v0 must have depth.

#include <memory>
#include <string>
#include <vector>

#include "core/geometry/image_pair.h"
#include "core/geometry/rigid3.h"
#include "core/nn/regnet_model.h"
#include "core/solver/lm_options.h"
#include "core/solver/registration_summary.h"

namespace regnet {

// Which pose Jacobian ModelProblem::Evaluate uses.
enum class ModelJacobianKind {
  // Eq. 5 + 7 on the model's features (`regnet-nj`, `learned-feature`): the
  // solver's fast path, as RunPipeline runs it.
  kNumerical,
  // The JPN's Jacobian (`regnet`); only at level 0, the JPN's level, and only
  // for a model that has a JPN.
  kLearned,
};
// "numerical" / "learned".
inline const char* ModelJacobianKindName(ModelJacobianKind kind) {
  return kind == ModelJacobianKind::kLearned ? "learned" : "numerical";
}

struct ModelProblemOptions {
  // LibTorch device the networks and the evaluation run on: "cpu", "cuda",
  // "cuda:1", ...
  std::string device = "cpu";
  // LibTorch intra-op threads, set at construction and before every
  // evaluation (0 = leave the current setting).
  int num_threads = 0;
  // Poses per batched solver call inside Evaluate (bounds memory: the level-3
  // Jacobian of the cpu config is ~0.6 MB per pose).
  int batch_size = 256;
  // How the LM step is damped. The learned methods (and training) use the
  // engine's default (RegistrationOptions::damping, Marquardt): keep it so
  // unless you study damping.
  DampingType damping = RegistrationOptions().damping;
  // A pose with fewer valid residual pixels than this is not valid
  // (CostAndStep::valid = false). 8 = what the learned methods use: level 0
  // of the cpu config has only 8 x 6 pixels.
  int min_valid_pixels = 8;
  // A warped point counts only with camera z above this (depth units).
  double min_z = RegistrationOptions().min_z;

  void Check() const;
};

// The members are virtual so that code outside libregnet_learned.so, which
// creates the problem through LearnedLibrary::CreateModelProblem
// (core/methods/learned_library.h), calls them without linking LibTorch.
class ModelProblem {
 public:
  // Loads the model file at `model_path` (throws regnet::Error naming the path
  // when it is missing or not a RegNet model), resizes `pair` to the model's
  // input size and computes both views' features. Throws regnet::Error when v0
  // has no depth or an image is empty.
  ModelProblem(const std::string& model_path, const ImagePair& pair,
               const ModelProblemOptions& options = ModelProblemOptions());
  virtual ~ModelProblem();
  ModelProblem(const ModelProblem&) = delete;
  ModelProblem& operator=(const ModelProblem&) = delete;

  // The model file's config, metadata and hash (print Brief() when loading).
  virtual const ModelInfo& info() const;
  virtual const ModelProblemOptions& options() const;
  // The model's feature levels: 4, 0 = coarsest (the JPN's level).
  virtual int NumLevels() const;
  // Grid of a level (the model's LevelWidth / LevelHeight).
  virtual int LevelWidth(int level) const;
  virtual int LevelHeight(int level) const;
  // Whether the model has a Jacobian Prediction Network (kLearned works).
  virtual bool HasLearnedJacobian() const;
  // The level the JPN predicts the Jacobian at (0).
  static constexpr int kLearnedLevel = 0;
  // The fixed damping the model was trained with (metadata "lm_lambda"; 1e-2,
  // the learned methods' fallback, when the file does not record it).
  virtual double FixedLambda() const;
  // Whether the learned methods run levels >= 1 with adaptive lambda (metadata
  // "lm_adaptive_fine_levels" = 1); level 0 always uses the fixed lambda.
  virtual bool AdaptiveFineLevels() const;

  // Cost and LM step with damping lambda at each pose (batched in chunks of
  // options.batch_size). Cost = mean over valid pixels of ||f1 - f2(tau)||^2
  // over the level's feature channels (the model's feature-metric cost).
  // Throws regnet::Error for a level out of range, or kLearned on a model
  // without a JPN or at a level other than kLearnedLevel.
  virtual std::vector<CostAndStep> Evaluate(
      const std::vector<Rigid3d>& cam1_from_cam0, int level, double lambda,
      ModelJacobianKind kind) const;
  virtual CostAndStep Evaluate(const Rigid3d& cam1_from_cam0, int level,
                               double lambda, ModelJacobianKind kind) const;

  // The solver settings of Evaluate: the problem's damping, min_valid_pixels
  // and min_z, fixed lambda, no autograd. Start from these for Solve so that
  // its steps are Evaluate's.
  virtual RegistrationOptions SolverOptions() const;
  // The LM the learned methods run at one level, from each start pose:
  // SolveLm on that level alone (as RunPipeline solves each level), with the
  // Jacobian `kind` as in Evaluate and `solver`'s iterations_per_level,
  // initial_lambda, adaptive_lambda and the rest of its LM settings, batched
  // in chunks of options().batch_size. Returns the final poses and, when
  // `summaries` is given, one summary per start.
  virtual std::vector<Rigid3d> Solve(
      const std::vector<Rigid3d>& cam1_from_cam0_starts, int level,
      ModelJacobianKind kind, const RegistrationOptions& solver,
      std::vector<RegistrationSummary>* summaries = nullptr) const;
  // Evaluate(starts, level, solver.initial_lambda, kind) into `evaluated` and
  // Solve(starts, level, kind, solver) in one pass, batch by batch: the
  // solver's first iteration takes the evaluated steps instead of evaluating
  // them again (for an energy landscape with its convergence basin). The
  // evaluation uses `solver`'s damping, min_valid_pixels and min_z, which
  // SolverOptions() sets to Evaluate's. Returns the final poses.
  virtual std::vector<Rigid3d> EvaluateAndSolve(
      const std::vector<Rigid3d>& cam1_from_cam0_starts, int level,
      ModelJacobianKind kind, const RegistrationOptions& solver,
      std::vector<CostAndStep>* evaluated) const;

 private:
  // Throws regnet::Error for a level out of range, or kLearned on a model
  // without a JPN or at a level other than kLearnedLevel.
  void CheckLevelAndKind(int level, ModelJacobianKind kind) const;

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace regnet
