#pragma once

#include <memory>
#include <vector>

#include "core/geometry/image_pair.h"
#include "core/geometry/rigid3.h"
#include "core/solver/lm_options.h"
#include "core/solver/registration_summary.h"

namespace regnet {

// The conventional direct problem of one pair: grey images of v0 and v1 and
// v0's depth at the working resolution, as a pyramid; the numerical Jacobian
// (Eq. 7). Build once, evaluate at many poses. Throws regnet::Error when v0 has
// no depth or the views' sizes disagree with their depth. Runs the fused host
// solver (core/solver/photometric_host_solver.h); TorchPhotometricProblem
// (core/nn/torch_photometric_problem.h) is the LibTorch reference it is
// tested against, on the same pyramid.
class PhotometricProblem {
 public:
  PhotometricProblem(const ImagePair& pair, const RegistrationOptions& options);
  ~PhotometricProblem();
  PhotometricProblem(const PhotometricProblem&) = delete;
  PhotometricProblem& operator=(const PhotometricProblem&) = delete;

  // Levels actually built, 0 = coarsest, NumLevels() - 1 = finest.
  int NumLevels() const;
  // Width and height of a level's grid.
  int LevelWidth(int level) const;
  int LevelHeight(int level) const;

  // Cost and LM step with damping lambda at each pose (batched in one call,
  // threaded over the poses; the values of the one-pose overload).
  std::vector<CostAndStep> Evaluate(const std::vector<Rigid3d>& cam1_from_cam0,
                                    int level, double lambda) const;
  CostAndStep Evaluate(const Rigid3d& cam1_from_cam0, int level,
                       double lambda) const;

  // Coarse-to-fine LM from `init` with the options given at construction.
  Rigid3d Solve(const Rigid3d& cam1_from_cam0_init,
                RegistrationSummary* summary) const;
  // The same LM at `level` alone (PhotometricHostSolver::SolveLevel): what
  // Solve gives on a problem whose pyramid is that level only.
  Rigid3d SolveLevel(const Rigid3d& cam1_from_cam0_init, int level,
                     RegistrationSummary* summary) const;
  // SolveLevel from each start, threaded over the starts (the poses the
  // one-start overload gives); `summaries` (optional) gets one per start.
  std::vector<Rigid3d> SolveLevel(
      const std::vector<Rigid3d>& cam1_from_cam0_inits, int level,
      std::vector<RegistrationSummary>* summaries) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace regnet
