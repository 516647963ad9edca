#pragma once

// Internal (LibTorch) API of the LM solver (paper Eq. 3), batched, coarse to
// fine, one implementation for inference (adaptive lambda, no grad) and
// training (fixed iterations, differentiable). Options: RegistrationOptions in
// core/solver/lm_options.h; each batch element's steps are judged and damped
// by an LmStrategy (core/solver/lm_strategy.h), as in the host solver.
//
// Sign convention. With r = f1 - f2(tau(x, T, D)) and J = dr/d delta, the
// linearisation r(delta) ~ r + J delta gives ||r + J delta||^2, minimised (with
// damping) by
//
//   delta = -(J^T J + lambda D)^-1 J^T r,     T <- exp(delta) * T.
//
// The paper's Eq. 3 writes delta = (J^T J + lambda I)^-1 (J^T r) without the
// minus: that is the same step when J is read as df2/d delta = -dr/d delta (or
// the update as T <- exp(-delta) T). We keep J = dr/d delta (Eq. 4-6 define it
// so, including their minus signs) and put the minus in the step.

#include <ATen/core/Tensor.h>

#include <vector>

#include "core/nn/jacobian_source.h"
#include "core/solver/lm_options.h"
#include "core/solver/registration_summary.h"

namespace regnet {

// One pyramid level given by the caller. Shapes: B batch, C channels, Ht x Wt
// the target (v1) grid.
struct LmLevel {
  at::Tensor f1;  // [B,C,H,W] source features (v0)
  at::Tensor f2;  // [B,C,Ht,Wt] target features (v1)
  at::Tensor K0;  // [B,3,3] v0 intrinsics at this level's H x W
  at::Tensor K1;  // [B,3,3] v1 intrinsics at Ht x Wt
  // [B,1,H,W] v0 depth (0 = invalid). May be undefined when depth_bases are
  // given (then D = ReLU(w^T B)).
  at::Tensor depth;
  // Optional depth basis [B,N,H,W] and weights [B,N]; refined with the pose
  // when this is the last level and options.refine_depth_weights.
  at::Tensor depth_bases;
  at::Tensor depth_weights;
  // Pose Jacobian; nullptr = the numerical Jacobian (Eq. 5 + 7) through a fast
  // path that samples f2 and its central differences in one grid_sample (equal
  // to NumericalJacobian except within 1.5 pixels of f2's border). Not owned.
  JacobianSource* jacobian = nullptr;
  // Iterations at this level; -1 = options.iterations_per_level.
  int iterations = -1;
  // Pyramid index passed to the Jacobian source as WarpState::level (SolveLm
  // sets it to the level's position, 0 = coarsest).
  int index = 0;
};

struct LmOutput {
  at::Tensor cam1_from_cam0;  // [B,4,4] final pose
  std::vector<at::Tensor>
      level_poses;           // [B,4,4] after each level, coarse first
  at::Tensor depth_weights;  // [B,N] refined (undefined without bases)
  at::Tensor depth;          // [B,1,H,W] last level's depth used
  std::vector<RegistrationSummary> summaries;  // one per batch element
};

// Coarse-to-fine LM over `levels` (coarsest first) from init [B,4,4]. In
// differentiable mode the outputs carry autograd history to the features,
// depth, depth bases / weights, init and whatever the Jacobian sources depend
// on. Pairs whose level has fewer than options.min_valid_pixels valid pixels
// stop there (kTooFewValidPixels) keeping their pose; no NaN is produced.
// `first`, when given, is EvaluateLmStep(levels[0], init,
// options.initial_lambda, options) computed by the caller (e.g. for an energy
// landscape at the same poses): the first iteration takes its step instead of
// evaluating it again, with the same result.
struct LmStep;
LmOutput SolveLm(const std::vector<LmLevel>& levels, const at::Tensor& init,
                 const RegistrationOptions& options,
                 const LmStep* first = nullptr);

// The residual, Jacobian and LM step of one level at a pose.
struct LmStep {
  at::Tensor cost;       // [B] mean over valid pixels of ||r_i||^2 (0 if none)
  at::Tensor num_valid;  // [B] int64
  at::Tensor residual;   // [B,C,H,W] f1 - f2_warped, zero where not valid
  at::Tensor hessian;    // [B,P,P] J^T J / n over valid pixels
  at::Tensor gradient;   // [B,P]   J^T r / n
  at::Tensor step;       // [B,P] -(H + lambda D)^-1 g; 0 where too few valid
  WarpState state;       // the warp at this pose
};

// Evaluates one level at pose [B,4,4] with damping lambda [B] (or a scalar).
// `with_depth_weights` adds the N depth-basis unknowns (the level needs bases
// and weights; `weights` overrides level.depth_weights when defined).
LmStep EvaluateLmStep(const LmLevel& level, const at::Tensor& pose,
                      const at::Tensor& lambda,
                      const RegistrationOptions& options,
                      bool with_depth_weights = false,
                      const at::Tensor& weights = at::Tensor());
LmStep EvaluateLmStep(const LmLevel& level, const at::Tensor& pose,
                      double lambda, const RegistrationOptions& options,
                      bool with_depth_weights = false,
                      const at::Tensor& weights = at::Tensor());

// The Gauss-Newton quantities of a level's Jacobian [B,H,W,C,P] (P = 6 + N):
// hessian [B,P,P] = J^T J / n and gradient [B,P] = J^T r / n over the valid
// pixels (valid [B,1,H,W] bool; residual [B,C,H,W], zero where not valid; n =
// max(num_valid, 1)). With autograd, the batched matrix products of the masked
// J; without (a CPU pose Jacobian, P = 6), one pass over J per pose with the
// same float sums in the same order, and no masked copy of J.
void NormalEquations(const at::Tensor& jacobian, const at::Tensor& valid,
                     const at::Tensor& residual, const at::Tensor& num_valid,
                     at::Tensor* hessian, at::Tensor* gradient);

// The batched LM step -(H + lambda D)^-1 g of hessian [B,P,P] and gradient
// [B,P] with damping lambda [B], solved in double and returned in hessian's
// type; zero where ok [B] is false. The tensor form of DampedStep
// (core/solver/lm_strategy.h): the same damping D, the same regulariser, but
// differentiable (autograd through H, g and lambda).
at::Tensor DampedStep(const at::Tensor& hessian, const at::Tensor& gradient,
                      const at::Tensor& lambda, const at::Tensor& ok,
                      DampingType damping);

// A one-pair level (batch 1) repeated along a batch of `batch` poses: f1, f2,
// depth, K0 and K1 expanded (no copy); everything else as in `level`.
LmLevel RepeatLevel(const LmLevel& level, int64_t batch);

// The host view of a batched step, one entry per pose: valid when at least
// min_valid_pixels pixels are valid (invalid entries keep cost 0, step 0).
std::vector<CostAndStep> ToCostAndSteps(const LmStep& step,
                                        int min_valid_pixels);

// Cost only (no Jacobian): mean ||r_i||^2 [B] and valid counts [B].
void EvaluateCost(const LmLevel& level, const at::Tensor& pose,
                  const RegistrationOptions& options, at::Tensor* cost,
                  at::Tensor* num_valid,
                  const at::Tensor& weights = at::Tensor());

}  // namespace regnet
