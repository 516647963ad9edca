#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/geometry/rigid3.h"
#include "core/geometry/se3.h"
#include "core/solver/lm_strategy.h"
#include "core/solver/photometric_problem.h"

namespace regnet {

// Slices of the registration energy around the ground-truth pose . A grid cell
// is the pose SE3Exp(delta) * T_gt, where delta = (rho, phi) (core/se3.h) is
// zero except along the one or two sliced axes.

// The six axes of delta: translation first, then rotation (radians).
enum PoseAxis { kTx = 0, kTy, kTz, kRx, kRy, kRz };

// "tx" ... "rz"; throws regnet::Error for anything else.
int ParsePoseAxis(const std::string& name);
const char* PoseAxisName(int axis);
inline bool IsRotationAxis(int axis) { return axis >= kRx; }

struct LandscapeGridSpec {
  // One or two distinct axes (kTx ... kRz).
  std::vector<int> axes;
  // Per axis, the half-width of the slice: the grid spans [-r, r] (radians for
  // rotation axes, depth units for translation axes).
  std::vector<double> half_ranges;
  // Cells per axis; odd puts the ground truth at the centre cell.
  int grid = 41;

  void Check() const;
  int NumCells() const;
  // Value along axis `k` (0 or 1) of grid index i in [0, grid).
  double Value(int k, int i) const;
  // Grid indices of a cell: cell = i + grid * j (j = 0 for 1-D slices).
  int CellIndex(int i, int j) const { return i + grid * j; }
  // The perturbation of a cell.
  Vector6d Delta(int cell) const;
  // The cell closest to delta = 0 (the ground truth).
  int GroundTruthCell() const;
};

// Cost and LM step (with damping lambda) of one problem at a batch of poses:
// one kind of Jacobian at one pyramid level, e.g. PhotometricProblem::Evaluate.
using CostStepEvaluator = std::function<std::vector<CostAndStep>(
    const std::vector<Rigid3d>& cam1_from_cam0, double lambda)>;

// An evaluator of the conventional photometric problem (numerical Jacobian, Eq.
// 7) at `level` of `problem` (which must outlive it).
CostStepEvaluator PhotometricEvaluator(const PhotometricProblem* problem,
                                       int level);

// The cost and the LM step at every cell.
struct LandscapeSlice {
  LandscapeGridSpec spec;
  // Per cell; NaN where the pose leaves too few valid pixels.
  std::vector<double> cost;
  std::vector<int> num_valid;
  // Per cell, the LM step delta (the pose after the step is SE3Exp(step) * T).
  std::vector<Vector6d> step;

  // The valid cell of smallest cost (-1 when none is valid).
  int MinCostCell() const;
};

// Evaluates the slice in batched calls of up to 256 poses.
LandscapeSlice ComputeLandscapeSlice(const LandscapeGridSpec& spec,
                                     const Rigid3d& cam1_from_cam0_gt,
                                     const CostStepEvaluator& evaluator,
                                     double lambda);

struct BasinOptions {
  // LM iterations from every cell.
  int iterations = 5;
  // Damping of the first step.
  double initial_lambda = 1e-3;
  // true: a step is taken only when it lowers the cost, lambda adapts per cell
  // (x lambda_up on rejection, x lambda_down on acceptance), as the
  // conventional method's solver does. false: every step is taken with constant
  // lambda (the learned methods' fixed damping).
  bool adaptive = true;
  double lambda_up = 10.0;
  double lambda_down = 0.1;
  // How the steps are damped; must match the evaluator's problem (the engine's
  // RegistrationOptions::damping) so that a step equals the evaluator's own.
  DampingType damping = DampingType::kHessianDiagonal;
  // Poses per evaluator call (bounds memory).
  int batch_size = 256;

  void Check() const;
};

// The convergence basin: K iterations from every cell, batched across cells:
// one evaluator call (in batch_size chunks) per iteration, the damped steps of
// all cells solved on the host from the returned H and g with the engine's
// DampedStep (core/solver/lm_strategy.h), so cells with different lambda share
// a call.
struct Basin {
  LandscapeGridSpec spec;
  std::vector<Rigid3d> final_pose;
  // Per cell, reprojection error (% of width, docs/PROTOCOL.md 3) before and
  // after.
  std::vector<double> initial_error_pct;
  std::vector<double> final_error_pct;
  // Wall time of the LM iterations (evaluator calls and host solves), ms.
  double iterations_ms = 0.0;
  // Wall time of everything, including the reprojection errors, ms.
  double time_ms = 0.0;
};

// `reprojection_pct(pose)` scores a pose, e.g. ReprojectionErrorPercent of the
// pair.
Basin ComputeBasin(
    const LandscapeGridSpec& spec, const Rigid3d& cam1_from_cam0_gt,
    const CostStepEvaluator& evaluator, const BasinOptions& options,
    const std::function<double(const Rigid3d&)>& reprojection_pct);

// The slice's step projected on the sliced axes, in grid cells per step (for
// arrows over a heat map): {du, dv} per cell, dv = 0 for 1-D slices.
std::vector<std::array<double, 2>> ProjectedSteps(const LandscapeSlice& slice);

// CSV: one row per cell with the axis values, the cost (column `cost_column`,
// e.g. "photometric_cost" or "feature_metric_cost") and num_valid of `slice`,
// then for each (name, slice) in `steps` the step components on the sliced
// axes, then for each (name, basin) the final reprojection error (and the
// initial one once). Written atomically.
void WriteLandscapeCsv(
    const std::string& path, const LandscapeSlice& slice,
    const std::vector<std::pair<std::string, const LandscapeSlice*>>& steps,
    const std::vector<std::pair<std::string, const Basin*>>& basins,
    const std::string& cost_column = "cost");

}  // namespace regnet
