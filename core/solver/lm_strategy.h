#pragma once

// The Levenberg-Marquardt strategy of every solver of the suite (paper Eq. 3):
// how the damped normal equations are formed and solved, when a step is
// accepted, how the damping lambda moves and when a level has converged. The
// host solver (photometric_host_solver.h) runs it per pair, the LibTorch solver
// (core/nn/torch_lm_solver.h) per batch element, and the landscape basins run
// those two solvers.

#include "core/geometry/se3.h"
#include "core/solver/lm_options.h"

namespace regnet {

// The damped matrix also gets eps * I with eps = kLmRelativeRegularizer *
// trace(H) / P + kLmAbsoluteRegularizer (P unknowns): it keeps the system
// solvable when H is rank deficient (no valid pixels, a depth basis without
// support), so that no NaN appears, also in autograd. The LibTorch solver's
// batched DampedStep adds the same.
inline constexpr double kLmRelativeRegularizer = 1e-9;
inline constexpr double kLmAbsoluteRegularizer = 1e-20;

// The LM step delta = -(H + lambda D)^-1 g (Eq. 3) with D = I or diag(H)
// (DampingType) and the regulariser above, by LU with partial pivoting. The
// pose after the step is SE3Exp(delta) * T.
Vector6d DampedStep(const Matrix6d& hessian, const Vector6d& gradient,
                    double lambda, DampingType damping);

// What LmStrategy::Update decided about one step.
struct LmStepVerdict {
  // The pose moves to the candidate.
  bool accepted = false;
  // Adaptive mode: the level has converged. The step norm is below
  // step_tolerance, or an accepted step lowered the cost by less than
  // cost_tolerance of it, or lambda has grown beyond max_lambda.
  bool converged = false;
  // Fixed mode: the candidate has fewer than min_valid_pixels valid pixels,
  // which ends the registration of the pair (its pose is kept).
  bool too_few_valid_pixels = false;
};

// The damping state of one LM run at one pyramid level: a new level starts a
// new strategy (lambda = initial_lambda).
//
// Adaptive mode (inference): a candidate is accepted only when it has enough
// valid pixels and a lower cost; lambda then becomes lambda * lambda_down
// (accepted) or lambda * lambda_up (rejected), clamped to [min_lambda,
// 10 max_lambda] so that lambda can pass max_lambda and end the level.
// Fixed mode (training): every candidate with enough valid pixels is taken
// with constant lambda, for a fixed number of iterations.
class LmStrategy {
 public:
  explicit LmStrategy(const RegistrationOptions& options);

  // The damping of the next step.
  double lambda() const { return lambda_; }

  // The next step with the current lambda (DampedStep).
  Vector6d ComputeStep(const Matrix6d& hessian, const Vector6d& gradient) const;

  // Judges a step of norm `step_norm` from a pose of cost `cost` to a
  // candidate of cost `new_cost` with `new_num_valid` valid pixels, and moves
  // lambda for the next step.
  LmStepVerdict Update(double cost, double new_cost, int new_num_valid,
                       double step_norm);

 private:
  bool adaptive_;
  int min_valid_pixels_;
  double lambda_up_, lambda_down_, min_lambda_, max_lambda_;
  double step_tolerance_, cost_tolerance_;
  DampingType damping_;
  double lambda_;
};

}  // namespace regnet
