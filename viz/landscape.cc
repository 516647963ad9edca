#include "viz/landscape.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>

#include "core/util/check.h"
#include "core/util/file_util.h"

namespace regnet {
namespace {
const char* const kAxisNames[6] = {"tx", "ty", "tz", "rx", "ry", "rz"};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

int ParsePoseAxis(const std::string& name) {
  for (int a = 0; a < 6; ++a) {
    if (name == kAxisNames[a]) return a;
  }
  REGNET_THROW() << "unknown pose axis '" << name
                 << "' (expected tx, ty, tz, rx, ry or rz)";
}

const char* PoseAxisName(int axis) {
  return axis >= 0 && axis < 6 ? kAxisNames[axis] : "?";
}

void LandscapeGridSpec::Check() const {
  REGNET_CHECK(axes.size() == 1 || axes.size() == 2)
      << "a landscape slice has 1 or 2 axes, got " << axes.size();
  REGNET_CHECK(half_ranges.size() == axes.size())
      << "need one range per axis, got " << half_ranges.size() << " for "
      << axes.size() << " axes";
  for (size_t k = 0; k < axes.size(); ++k) {
    REGNET_CHECK(axes[k] >= 0 && axes[k] < 6)
        << "pose axis out of range: " << axes[k];
    REGNET_CHECK(half_ranges[k] > 0.0 && std::isfinite(half_ranges[k]))
        << "range of axis " << PoseAxisName(axes[k]) << " must be > 0, got "
        << half_ranges[k];
  }
  REGNET_CHECK(axes.size() == 1 || axes[0] != axes[1])
      << "the two slice axes must differ, got " << PoseAxisName(axes[0])
      << " twice";
  REGNET_CHECK(grid >= 2 && grid <= 1001)
      << "grid must be in [2, 1001], got " << grid;
}

int LandscapeGridSpec::NumCells() const {
  return axes.size() == 1 ? grid : grid * grid;
}

double LandscapeGridSpec::Value(int k, int i) const {
  return -half_ranges[k] + 2.0 * half_ranges[k] * i / (grid - 1);
}

Vector6d LandscapeGridSpec::Delta(int cell) const {
  Vector6d delta = Vector6d::Zero();
  delta[axes[0]] = Value(0, cell % grid);
  if (axes.size() == 2) delta[axes[1]] = Value(1, cell / grid);
  return delta;
}

int LandscapeGridSpec::GroundTruthCell() const {
  const int c = (grid - 1) / 2;  // exact for odd grids
  return axes.size() == 1 ? c : CellIndex(c, c);
}

CostStepEvaluator PhotometricEvaluator(const PhotometricProblem* problem,
                                       int level) {
  REGNET_CHECK(level >= 0 && level < problem->NumLevels())
      << "pyramid level " << level << " out of range [0, "
      << problem->NumLevels() << ")";
  return [problem, level](const std::vector<Rigid3d>& poses, double lambda) {
    return problem->Evaluate(poses, level, lambda);
  };
}

int LandscapeSlice::MinCostCell() const {
  int best = -1;
  for (size_t i = 0; i < cost.size(); ++i) {
    if (std::isnan(cost[i])) continue;
    if (best < 0 || cost[i] < cost[best]) best = static_cast<int>(i);
  }
  return best;
}

BasinSolver PhotometricBasinSolver(const PhotometricProblem* problem,
                                   int level) {
  REGNET_CHECK(level >= 0 && level < problem->NumLevels())
      << "pyramid level " << level << " out of range [0, "
      << problem->NumLevels() << ")";
  return [problem, level](const std::vector<Rigid3d>& starts) {
    return problem->SolveLevel(starts, level, nullptr);
  };
}

LandscapeJacobian PhotometricLandscapeJacobian(
    const PhotometricProblem* problem, int level) {
  LandscapeJacobian j;
  j.name = "numerical";
  j.evaluate = PhotometricEvaluator(problem, level);
  j.solve = PhotometricBasinSolver(problem, level);
  return j;
}

namespace {

// fn(items) in calls of at most `batch` items, each returning one result per
// item; `what` names fn in the error.
template <typename In, typename Out, typename Fn>
std::vector<Out> CallChunked(const std::vector<In>& items, int batch,
                             const char* what, const Fn& fn) {
  REGNET_CHECK(batch >= 1) << "landscape batch size must be >= 1";
  std::vector<Out> out;
  out.reserve(items.size());
  for (size_t start = 0; start < items.size(); start += batch) {
    const std::vector<In> chunk(
        items.begin() + start,
        items.begin() +
            std::min(items.size(), start + static_cast<size_t>(batch)));
    std::vector<Out> part = fn(chunk);
    REGNET_CHECK(part.size() == chunk.size())
        << "landscape " << what << " returned " << part.size()
        << " results for " << chunk.size() << " poses";
    out.insert(out.end(), part.begin(), part.end());
  }
  return out;
}

// The pose of every cell.
std::vector<Rigid3d> CellPoses(const LandscapeGridSpec& spec,
                               const Rigid3d& cam1_from_cam0_gt) {
  std::vector<Rigid3d> poses(spec.NumCells());
  for (int cell = 0; cell < spec.NumCells(); ++cell)
    poses[cell] = PerturbLeft(spec.Delta(cell), cam1_from_cam0_gt);
  return poses;
}

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now() - start)
      .count();
}

// The slice of the evaluations `out` of every cell.
LandscapeSlice SliceOf(const LandscapeGridSpec& spec,
                       const std::vector<CostAndStep>& out) {
  LandscapeSlice slice;
  slice.spec = spec;
  const int n = spec.NumCells();
  slice.cost.assign(n, kNaN);
  slice.num_valid.assign(n, 0);
  slice.step.assign(n, Vector6d::Zero());
  for (int cell = 0; cell < n; ++cell) {
    slice.num_valid[cell] = out[cell].num_valid;
    if (!out[cell].valid) continue;
    slice.cost[cell] = out[cell].cost;
    slice.step[cell] = out[cell].step;
  }
  return slice;
}

}  // namespace

LandscapeSlice ComputeLandscapeSlice(const LandscapeGridSpec& spec,
                                     const Rigid3d& cam1_from_cam0_gt,
                                     const CostStepEvaluator& evaluator,
                                     double lambda, int batch_size) {
  spec.Check();
  return SliceOf(spec, CallChunked<Rigid3d, CostAndStep>(
                           CellPoses(spec, cam1_from_cam0_gt), batch_size,
                           "evaluator", [&](const std::vector<Rigid3d>& poses) {
                             return evaluator(poses, lambda);
                           }));
}

namespace {

// The basin's final poses of `solver` from `starts`, in calls of up to
// `batch_size` starts; iterations_ms is their wall time.
Basin SolveBasin(const LandscapeGridSpec& spec,
                 const std::vector<Rigid3d>& starts, const BasinSolver& solver,
                 int batch_size, ProgressBar* progress) {
  const auto start = std::chrono::steady_clock::now();
  Basin basin;
  basin.spec = spec;
  basin.final_pose = CallChunked<Rigid3d, Rigid3d>(
      starts, batch_size, "solver", [&](const std::vector<Rigid3d>& chunk) {
        std::vector<Rigid3d> out = solver(chunk);
        if (progress != nullptr) progress->Increment(chunk.size());
        return out;
      });
  basin.iterations_ms = MillisecondsSince(start);
  return basin;
}

// The slice and the basin of one kind of Jacobian through its
// evaluate_and_solve, in calls of up to `batch_size` starts (each advances
// `progress` by its starts).
void SolveSliceAndBasin(const LandscapeGridSpec& spec,
                        const std::vector<Rigid3d>& starts,
                        const SliceAndBasinSolver& solver, double lambda,
                        int batch_size, ProgressBar* progress,
                        LandscapeRun* run) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<CostAndStep> evaluated;
  evaluated.reserve(starts.size());
  run->basin.spec = spec;
  run->basin.final_pose = CallChunked<Rigid3d, Rigid3d>(
      starts, batch_size, "solver", [&](const std::vector<Rigid3d>& chunk) {
        std::vector<CostAndStep> part;
        std::vector<Rigid3d> out = solver(chunk, lambda, &part);
        REGNET_CHECK(part.size() == chunk.size())
            << "landscape evaluate_and_solve returned " << part.size()
            << " evaluations for " << chunk.size() << " poses";
        evaluated.insert(evaluated.end(), part.begin(), part.end());
        progress->Increment(chunk.size());
        return out;
      });
  run->basin.iterations_ms = MillisecondsSince(start);
  run->slice = SliceOf(spec, evaluated);
}

// Scores the starts and every basin's final poses in one reprojection_pct
// call; each basin's time_ms is its iterations plus that pass.
void ScoreBasins(const std::vector<Rigid3d>& starts,
                 const ReprojectionScorer& reprojection_pct,
                 const std::vector<Basin*>& basins) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<Rigid3d> poses = starts;
  for (const Basin* b : basins)
    poses.insert(poses.end(), b->final_pose.begin(), b->final_pose.end());
  const std::vector<double> errors = reprojection_pct(poses);
  REGNET_CHECK(errors.size() == poses.size())
      << "landscape reprojection error returned " << errors.size()
      << " values for " << poses.size() << " poses";
  const double ms = MillisecondsSince(start);
  const auto n = static_cast<std::ptrdiff_t>(starts.size());
  for (size_t k = 0; k < basins.size(); ++k) {
    Basin* b = basins[k];
    b->initial_error_pct.assign(errors.begin(), errors.begin() + n);
    const auto first = errors.begin() + static_cast<std::ptrdiff_t>(k + 1) * n;
    b->final_error_pct.assign(first, first + n);
    b->time_ms = b->iterations_ms + ms;
  }
}

}  // namespace

Basin ComputeBasin(const LandscapeGridSpec& spec,
                   const Rigid3d& cam1_from_cam0_gt, const BasinSolver& solver,
                   const ReprojectionScorer& reprojection_pct, int batch_size,
                   ProgressBar* progress) {
  spec.Check();
  const std::vector<Rigid3d> starts = CellPoses(spec, cam1_from_cam0_gt);
  Basin basin = SolveBasin(spec, starts, solver, batch_size, progress);
  ScoreBasins(starts, reprojection_pct, {&basin});
  return basin;
}

void LandscapeOptions::Check() const {
  spec.Check();
  REGNET_CHECK(lambda >= 0.0 && std::isfinite(lambda))
      << "landscape lambda must be finite and >= 0, got " << lambda;
  REGNET_CHECK(batch_size >= 1)
      << "landscape batch size must be >= 1, got " << batch_size;
}

LandscapeResult ComputeLandscape(const LandscapeProblem& problem,
                                 const LandscapeOptions& options) {
  options.Check();
  REGNET_CHECK(!problem.jacobians.empty())
      << "a landscape needs at least one kind of Jacobian";
  REGNET_CHECK(!options.basin || problem.reprojection_pct)
      << "the landscape basin needs a reprojection error";
  LandscapeResult result;
  result.spec = options.spec;
  result.has_basin = options.basin;
  const bool basin = options.basin;
  for (const LandscapeJacobian& jacobian : problem.jacobians) {
    REGNET_CHECK(jacobian.evaluate &&
                 (!basin || jacobian.solve || jacobian.evaluate_and_solve))
        << "landscape Jacobian '" << jacobian.name
        << "' needs an evaluator and, for the basin, a solver";
    LandscapeRun run;
    run.name = jacobian.name;
    if (!basin || !jacobian.evaluate_and_solve) {
      run.slice = ComputeLandscapeSlice(options.spec, problem.cam1_from_cam0_gt,
                                        jacobian.evaluate, options.lambda,
                                        options.batch_size);
    }
    result.runs.push_back(std::move(run));
  }
  if (!basin) return result;
  ProgressBar progress("landscape basin",
                       static_cast<int64_t>(options.spec.NumCells()) *
                           static_cast<int64_t>(problem.jacobians.size()),
                       !options.show_progress);
  const std::vector<Rigid3d> starts =
      CellPoses(options.spec, problem.cam1_from_cam0_gt);
  std::vector<Basin*> basins;
  for (size_t k = 0; k < problem.jacobians.size(); ++k) {
    const LandscapeJacobian& jacobian = problem.jacobians[k];
    LandscapeRun& run = result.runs[k];
    if (jacobian.evaluate_and_solve) {
      SolveSliceAndBasin(options.spec, starts, jacobian.evaluate_and_solve,
                         options.lambda, options.batch_size, &progress, &run);
    } else {
      run.basin = SolveBasin(options.spec, starts, jacobian.solve,
                             options.batch_size, &progress);
    }
    basins.push_back(&run.basin);
  }
  progress.Finish();
  ScoreBasins(starts, problem.reprojection_pct, basins);
  return result;
}

std::vector<std::array<double, 2>> ProjectedSteps(const LandscapeSlice& slice) {
  const LandscapeGridSpec& s = slice.spec;
  std::vector<std::array<double, 2>> out(slice.step.size(), {0.0, 0.0});
  for (size_t cell = 0; cell < slice.step.size(); ++cell) {
    for (size_t k = 0; k < s.axes.size(); ++k) {
      const double spacing = 2.0 * s.half_ranges[k] / (s.grid - 1);
      out[cell][k] = slice.step[cell][s.axes[k]] / spacing;
    }
  }
  return out;
}

void WriteLandscapeCsv(const std::string& path, const LandscapeResult& result,
                       const std::string& cost_column) {
  const LandscapeGridSpec& s = result.spec;
  const LandscapeSlice& slice = result.cost();
  std::ostringstream csv;
  csv.precision(9);
  for (size_t k = 0; k < s.axes.size(); ++k) {
    csv << PoseAxisName(s.axes[k]) << (IsRotationAxis(s.axes[k]) ? "_deg" : "")
        << ",";
  }
  csv << cost_column << ",num_valid";
  for (const LandscapeRun& run : result.runs) {
    REGNET_CHECK(run.slice.step.size() == slice.cost.size())
        << path << ": step slice '" << run.name << "' has a different grid";
    for (int a : s.axes) csv << ",step_" << PoseAxisName(a) << "_" << run.name;
  }
  if (result.has_basin) {
    csv << ",initial_reproj_pct";
    for (const LandscapeRun& run : result.runs) {
      REGNET_CHECK(run.basin.final_error_pct.size() == slice.cost.size())
          << path << ": basin '" << run.name << "' has a different grid";
      csv << ",final_reproj_pct_" << run.name;
    }
  }
  csv << "\n";
  for (int cell = 0; cell < s.NumCells(); ++cell) {
    const Vector6d delta = s.Delta(cell);
    for (int a : s.axes) {
      csv << (IsRotationAxis(a) ? delta[a] * 180.0 / M_PI : delta[a]) << ",";
    }
    csv << slice.cost[cell] << "," << slice.num_valid[cell];
    for (const LandscapeRun& run : result.runs) {
      for (int a : s.axes) {
        const double v = run.slice.step[cell][a];
        csv << "," << (IsRotationAxis(a) ? v * 180.0 / M_PI : v);
      }
    }
    if (result.has_basin) {
      csv << "," << result.runs.front().basin.initial_error_pct[cell];
      for (const LandscapeRun& run : result.runs)
        csv << "," << run.basin.final_error_pct[cell];
    }
    csv << "\n";
  }
  WriteFileAtomic(path, csv.str());
}

}  // namespace regnet
