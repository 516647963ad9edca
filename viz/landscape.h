#pragma once

#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "core/geometry/rigid3.h"
#include "core/geometry/se3.h"
#include "core/solver/photometric_problem.h"
#include "core/util/progress_bar.h"

namespace regnet {

// Slices of the registration energy around the ground-truth pose. A grid cell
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
  std::vector<int> axes = {kRx, kTz};
  // Per axis, the half-width of the slice: the grid spans [-r, r] (radians for
  // rotation axes, depth units for translation axes).
  std::vector<double> half_ranges = {10.0 * M_PI / 180.0, 0.2};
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

// The registration's own LM at one pyramid level from each start pose (the
// solver and the options `regnet register` runs, restricted to that level);
// returns the final poses, e.g. PhotometricProblem::SolveLevel per start.
using BasinSolver = std::function<std::vector<Rigid3d>(
    const std::vector<Rigid3d>& cam1_from_cam0_starts)>;

// The slice and the basin from the same starts in one pass: the cost and LM
// step with damping lambda at each start into `evaluated` (a
// CostStepEvaluator's values), and the final poses of the registration's LM
// from them, whose first iteration takes those steps (lambda is its first
// damping), e.g. ModelProblem::EvaluateAndSolve.
using SliceAndBasinSolver = std::function<std::vector<Rigid3d>(
    const std::vector<Rigid3d>& cam1_from_cam0_starts, double lambda,
    std::vector<CostAndStep>* evaluated)>;

// The reprojection error (% of the width, docs/PROTOCOL.md 3) of each pose,
// e.g. ReprojectionErrorEvaluator::Percent of the pair (core/eval/metrics.h).
using ReprojectionScorer = std::function<std::vector<double>(
    const std::vector<Rigid3d>& cam1_from_cam0)>;

// An evaluator of the conventional photometric problem (numerical Jacobian, Eq.
// 7) at `level` of `problem` (which must outlive it).
CostStepEvaluator PhotometricEvaluator(const PhotometricProblem* problem,
                                       int level);

// The host solver at `level` of `problem` alone (problem->SolveLevel, threaded
// over the starts), with
// the options the problem was built with: its iterations_per_level,
// initial_lambda and adaptive_lambda make the basin's K iterations, first
// damping and mode. `problem` must outlive it.
BasinSolver PhotometricBasinSolver(const PhotometricProblem* problem,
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

// Evaluates the slice in calls of up to `batch_size` poses.
LandscapeSlice ComputeLandscapeSlice(const LandscapeGridSpec& spec,
                                     const Rigid3d& cam1_from_cam0_gt,
                                     const CostStepEvaluator& evaluator,
                                     double lambda, int batch_size = 256);

// The convergence basin: the registration's LM from every cell.
struct Basin {
  LandscapeGridSpec spec;
  std::vector<Rigid3d> final_pose;
  // Per cell, reprojection error (% of width, docs/PROTOCOL.md 3) before and
  // after.
  std::vector<double> initial_error_pct;
  std::vector<double> final_error_pct;
  // Wall time of the LM (the solver calls; with
  // LandscapeJacobian::evaluate_and_solve they include the slice's evaluation,
  // the LM's first), ms.
  double iterations_ms = 0.0;
  // Wall time of the LM plus the reprojection errors, ms (ComputeLandscape
  // scores the starts and all kinds' final poses in one pass).
  double time_ms = 0.0;
};

// Runs `solver` from every cell in calls of up to `batch_size` starts (each
// call advances `progress`, when given, by its starts), then scores the
// starts and the final poses in one `reprojection_pct` call.
Basin ComputeBasin(const LandscapeGridSpec& spec,
                   const Rigid3d& cam1_from_cam0_gt, const BasinSolver& solver,
                   const ReprojectionScorer& reprojection_pct,
                   int batch_size = 256, ProgressBar* progress = nullptr);

// One kind of Jacobian of the problem a landscape slices.
struct LandscapeJacobian {
  // Name in the CSV columns and figure titles: "numerical", "learned".
  std::string name;
  // The cost and the LM step at poses (the slice and its step field).
  CostStepEvaluator evaluate;
  // The registration's LM with this Jacobian (the basin).
  BasinSolver solve;
  // Optional: both in one pass, the slice's steps reused as the basin's first
  // (used for the slice and the basin when set and the basin runs).
  SliceAndBasinSolver evaluate_and_solve;
};

// The numerical Jacobian of `level` of `problem` (PhotometricEvaluator and
// PhotometricBasinSolver); `problem` must outlive it.
LandscapeJacobian PhotometricLandscapeJacobian(
    const PhotometricProblem* problem, int level);

// What a landscape slices: one cost at one pyramid level of one pair, with
// one or more kinds of Jacobian.
struct LandscapeProblem {
  // The pose the slice is centred on.
  Rigid3d cam1_from_cam0_gt;
  // The kinds of Jacobian, in output order; the cost is the first kind's.
  std::vector<LandscapeJacobian> jacobians;
  // Scores the basin's poses: reprojection error in % of the width.
  ReprojectionScorer reprojection_pct;
};

struct LandscapeOptions {
  // The slice: one or two axes, their half-ranges and the cells per axis.
  LandscapeGridSpec spec;
  // Damping of the step field (the basin's first damping is the solver's).
  double lambda = 1e-3;
  // Run the convergence basin of every kind of Jacobian.
  bool basin = true;
  // Poses per evaluator or solver call (bounds memory).
  int batch_size = 256;
  // A progress bar of the basin's cells on stderr.
  bool show_progress = false;

  void Check() const;
};

// One kind of Jacobian's slice and basin.
struct LandscapeRun {
  std::string name;
  LandscapeSlice slice;
  // Empty (no cells) without LandscapeOptions::basin.
  Basin basin;
};

struct LandscapeResult {
  LandscapeGridSpec spec;
  // One per LandscapeProblem::jacobians, in that order.
  std::vector<LandscapeRun> runs;
  // Whether the runs have basins.
  bool has_basin = false;

  // The first kind's slice: the cost the landscape shows.
  const LandscapeSlice& cost() const { return runs.front().slice; }
};

// The slice (and with options.basin the basin) of every kind of Jacobian of
// `problem`.
LandscapeResult ComputeLandscape(const LandscapeProblem& problem,
                                 const LandscapeOptions& options);

// The slice's step projected on the sliced axes, in grid cells per step (for
// arrows over a heat map): {du, dv} per cell, dv = 0 for 1-D slices.
std::vector<std::array<double, 2>> ProjectedSteps(const LandscapeSlice& slice);

// CSV: one row per cell with the axis values, the cost of result.cost()
// (column `cost_column`, e.g. "photometric_cost" or "feature_metric_cost") and
// its num_valid, then for each run the step components on the sliced axes,
// then with basins the initial reprojection error once and each run's final
// one. Written atomically.
void WriteLandscapeCsv(const std::string& path, const LandscapeResult& result,
                       const std::string& cost_column = "cost");

}  // namespace regnet
