#pragma once

#include <memory>
#include <vector>

#include "core/geometry/image_pair.h"
#include "core/geometry/rigid3.h"
#include "core/solver/lm_options.h"
#include "core/solver/registration_summary.h"

namespace regnet {

// The conventional photometric problem of PhotometricProblem run by the
// LibTorch solver (SolveLm on one-element batches) instead of the host
// solver: the reference the host path is tested against, on the same
// pyramid (core/solver/photometric_pyramid.h).
class TorchPhotometricProblem {
 public:
  TorchPhotometricProblem(const ImagePair& pair,
                          const RegistrationOptions& options);
  ~TorchPhotometricProblem();
  TorchPhotometricProblem(const TorchPhotometricProblem&) = delete;
  TorchPhotometricProblem& operator=(const TorchPhotometricProblem&) = delete;

  // Levels actually built, 0 = coarsest.
  int NumLevels() const;
  int LevelWidth(int level) const;
  int LevelHeight(int level) const;

  // Cost and LM step with damping lambda at each pose, in one batch.
  std::vector<CostAndStep> Evaluate(const std::vector<Rigid3d>& cam1_from_cam0,
                                    int level, double lambda) const;
  CostAndStep Evaluate(const Rigid3d& cam1_from_cam0, int level,
                       double lambda) const;

  // Coarse-to-fine LM from `init` with the options given at construction.
  Rigid3d Solve(const Rigid3d& cam1_from_cam0_init,
                RegistrationSummary* summary) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace regnet
