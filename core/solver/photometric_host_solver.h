#pragma once

// The fused host (plain C++, no LibTorch) Levenberg-Marquardt solver of the
// single-channel photometric problem: the inference path of the
// `conventional` method. It runs the same algorithm as SolveLm
// (core/nn/torch_lm_solver.h) on one pair -- residual r = f1 - f2(tau(x, T, D))
// (Eq. 1), numerical Jacobian = Eq. 7 central differences of f2 chained with
// the analytic d(u,v)/d delta of the left perturbation exp(delta) * T (Eq. 5),
// step -(J^T J + lambda D)^-1 J^T r, the same LmStrategy (damping,
// acceptance test, lambda update), termination reasons and per-iteration trace
// -- but in one pass over the pixels per evaluation instead of a chain of
// tensor operations.
//
// Per level, once: f2 and its central-difference gradient images interleaved
// (one bilinear tap reads all three), v0's pixels back-projected (X = D K0^-1
// (x + 0.5, y + 0.5, 1)). Per evaluation: warp, sample, J row, and the sums
// J^T J, J^T r, r^T r.

#include <memory>
#include <vector>

#include "core/geometry/rigid3.h"
#include "core/geometry/se3.h"
#include "core/solver/lm_options.h"
#include "core/solver/photometric_pyramid.h"
#include "core/solver/registration_summary.h"

namespace regnet {

namespace internal {
// A pyramid level prepared for the per-pixel loop (defined in the .cc file).
struct PhotometricHostLevel;
}  // namespace internal

// One residual term at a pose (diagnostics and tests).
struct PhotometricTerm {
  // The v0 pixel (column, row) of the term.
  int x = 0;
  int y = 0;
  // In front of v1 (z > min_z) and inside it (core/warp.h BilinearInside).
  bool valid = false;
  // r = f1 - f2(tau(x, T, D)); 0 when not valid.
  double residual = 0.0;
  // dr/d delta (numerical image gradient x analytic warp derivative); zero
  // when not valid.
  Eigen::Matrix<double, 1, 6> jacobian = Eigen::Matrix<double, 1, 6>::Zero();
};

class PhotometricHostSolver {
 public:
  // `levels` coarsest first (BuildPhotometricPyramid). Uses the LM settings of
  // `options` (num_levels, width and height are the caller's business: the
  // levels are given) and its pixel selection (min_gradient,
  // max_points_per_level); `differentiable` and `refine_depth_weights` do not
  // apply (there is nothing to differentiate and no depth basis).
  PhotometricHostSolver(std::vector<PhotometricLevel> levels,
                        const RegistrationOptions& options);
  ~PhotometricHostSolver();
  PhotometricHostSolver(const PhotometricHostSolver&) = delete;
  PhotometricHostSolver& operator=(const PhotometricHostSolver&) = delete;

  int NumLevels() const;
  const PhotometricLevel& Level(int level) const;
  // v0 pixels that enter the cost at a level (depth > 0 and, with
  // options.min_gradient > 0, a large enough image gradient; with
  // options.max_points_per_level, the best of each block).
  int NumSelectedPixels(int level) const;

  // Cost, valid count and LM step with damping lambda at a pose, as
  // PhotometricProblem::Evaluate.
  CostAndStep Evaluate(const Rigid3d& cam1_from_cam0, int level,
                       double lambda) const;
  // Evaluate at each pose, threaded over the poses (options.num_threads, one
  // pose per thread; the sums do not depend on the thread count, so the values
  // are Evaluate's pose by pose).
  std::vector<CostAndStep> Evaluate(const std::vector<Rigid3d>& cam1_from_cam0,
                                    int level, double lambda) const;
  // Cost (mean ||r_i||^2 over valid pixels, 0 when none) and valid count only.
  double EvaluateCost(const Rigid3d& cam1_from_cam0, int level,
                      int* num_valid) const;
  // Every selected v0 pixel's term, in row-major pixel order.
  std::vector<PhotometricTerm> Terms(const Rigid3d& cam1_from_cam0,
                                     int level) const;

  // Coarse-to-fine LM from `init` (the schedule of SolveLm: initial cost at
  // the finest level, per level a fresh LmStrategy (core/solver/lm_strategy.h)
  // deciding steps, lambda and convergence, kTooFewValidPixels keeping the
  // pose).
  Rigid3d Solve(const Rigid3d& cam1_from_cam0_init,
                RegistrationSummary* summary) const;
  // The same LM at `level` alone, as a solver built on that level only runs
  // it (the landscape basin at a sliced level).
  Rigid3d SolveLevel(const Rigid3d& cam1_from_cam0_init, int level,
                     RegistrationSummary* summary) const;
  // SolveLevel from each start, threaded over the starts as the batched
  // Evaluate; `summaries` (optional) gets one per start.
  std::vector<Rigid3d> SolveLevel(
      const std::vector<Rigid3d>& cam1_from_cam0_inits, int level,
      std::vector<RegistrationSummary>* summaries) const;

 private:
  // Evaluate with the pixel sums on `num_threads` threads.
  CostAndStep EvaluateOne(const Rigid3d& cam1_from_cam0, int level,
                          double lambda, int num_threads) const;
  // Levels first_level..last_level in order, the pixel sums on `num_threads`
  // threads; the initial and final costs are at last_level.
  Rigid3d SolveLevels(const Rigid3d& cam1_from_cam0_init, int first_level,
                      int last_level, int num_threads,
                      RegistrationSummary* summary) const;
  // The iterations of one level from *cam1_from_cam0 (moved to the result);
  // false when the pair stops there with too few valid pixels.
  bool SolveOneLevel(int level, int num_threads, Rigid3d* cam1_from_cam0,
                     RegistrationSummary* summary) const;
  // Threads per pose when `num_poses` poses share options.num_threads: all of
  // them for one pose, else one (the poses are spread over the threads).
  int ThreadsPerPose(size_t num_poses) const;

  RegistrationOptions options_;
  std::vector<PhotometricLevel> levels_;
  std::vector<std::unique_ptr<internal::PhotometricHostLevel>> host_levels_;
};

}  // namespace regnet
