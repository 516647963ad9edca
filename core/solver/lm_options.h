#pragma once

// The options of the direct Levenberg-Marquardt registration engine (paper
// Eq. 3) and the cost / step of one pose, shared by the host solver, the
// LibTorch solver (core/nn/torch_lm_solver.h) and the landscape.

#include "core/geometry/rigid3.h"
#include "core/geometry/se3.h"

namespace regnet {

// How the normal equations are damped (paper Eq. 3).
enum class DampingType {
  // (J^T J + lambda I): Eq. 3 literally. lambda is in units of the (per-pixel
  // mean) Hessian, so its useful range depends on the feature scale.
  kIdentity,
  // (J^T J + lambda diag(J^T J)) (Marquardt): invariant to the scale of each
  // unknown (translation vs rotation vs depth weights).
  kHessianDiagonal,
};

struct RegistrationOptions {
  // Pyramid levels RegisterDirect / PhotometricProblem build (each level halves
  // the resolution; fewer when the image gets smaller than 8 pixels). SolveLm
  // uses the levels it is given and ignores this.
  int num_levels = 4;
  // LM iterations per pyramid level (docs/PROTOCOL.md budget: 5). A rejected
  // step in adaptive mode counts as an iteration.
  int iterations_per_level = 5;
  // Damping of the first step at every level.
  double initial_lambda = 1e-3;
  // Adaptive mode: lambda *= lambda_up after a rejected step ...
  double lambda_up = 10.0;
  // ... and lambda *= lambda_down after an accepted one.
  double lambda_down = 0.1;
  // Adaptive mode: the level stops (converged) when lambda exceeds this.
  double max_lambda = 1e10;
  // Lower clamp on lambda, keeps the damped system well conditioned.
  double min_lambda = 1e-10;
  // See DampingType.
  DampingType damping = DampingType::kHessianDiagonal;
  // true: accept a step only if it lowers the cost, adapt lambda (inference).
  // false: every step is taken with constant lambda, a fixed number of
  // iterations per level (training; the same code path).
  bool adaptive_lambda = true;
  // Keep the autograd graph through warping, the Jacobian and the damped solve
  // (training). false runs under no-grad.
  bool differentiable = false;
  // Fewer valid residual pixels than this at a level ends the registration of
  // that pair with TerminationType::kTooFewValidPixels; the pose is kept.
  int min_valid_pixels = 32;
  // Adaptive mode: a level has converged when the step norm falls below this...
  double step_tolerance = 1e-7;
  // ... or an accepted step lowers the cost by less than this fraction.
  double cost_tolerance = 1e-7;
  // Jointly optimise the depth-basis weights w (D = ReLU(w^T B)) with the pose
  // at the finest level (pose + N unknowns) when that level has depth bases.
  bool refine_depth_weights = false;
  // A warped point counts only with camera z above this (depth units).
  double min_z = 1e-6;
  // Working resolution of RegisterDirect / PhotometricProblem: images, depth
  // and cameras are resized to width x height first. 0 x 0 = the stored size.
  int width = 0;
  int height = 0;
  // Threads: LibTorch intra-op threads set before solving (torch backend,
  // SolveLm; 0 = leave the current setting), or ParallelFor threads over
  // pixel blocks (host backend; 0 or 1 = the calling thread only).
  int num_threads = 0;
  // Record per-iteration IterationRecords in the summaries (costs a host sync
  // per iteration; cheap at these sizes).
  bool record_iterations = true;
  // Host backend only: v0 pixels whose grey-level gradient magnitude (central
  // differences, grey levels in [0, 1] per pixel, at each pyramid level) is
  // below this are left out of the cost. A pixel in a flat patch of I1 carries
  // no photometric information about the pose at the solution; skipping it
  // saves time. 0 = every pixel with depth (what the torch backend does).
  double min_gradient = 0.0;
  // Host backend only: a level with more candidate pixels (depth > 0 and
  // passing min_gradient) than this keeps only the pixel of largest grey-level
  // gradient in each b x b block, with the smallest b that keeps at most this
  // many: an even spread of the informative pixels (as DSO picks its points)
  // at a fraction of the work. 0 = every candidate pixel (what the torch
  // backend does); otherwise at least min_valid_pixels.
  int max_points_per_level = 0;

  void Check() const;
};

// The cost and LM step of the photometric problem at one pose (for energy
// landscapes and tests). Cost = mean over valid pixels of ||r_i||^2 with
// r_i = f1(x_i) - f2(tau(x_i, T, D)) (grey levels in [0, 1] for the
// conventional problem).
struct CostAndStep {
  // num_valid >= min_valid_pixels; otherwise cost = 0 and step = 0.
  bool valid = false;
  double cost = 0.0;
  int num_valid = 0;
  // The LM step delta = -(H + lambda D)^-1 g: the pose after the step is
  // SE3Exp(step) * T.
  Vector6d step = Vector6d::Zero();
  // Gauss-Newton quantities, per-pixel means: H = J^T J / n, g = J^T r / n.
  Matrix6d hessian = Matrix6d::Zero();
  Vector6d gradient = Vector6d::Zero();
};

}  // namespace regnet
