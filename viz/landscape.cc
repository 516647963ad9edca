#include "viz/landscape.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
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

namespace {

// evaluator(poses, lambda) in chunks of at most `batch` poses.
std::vector<CostAndStep> EvaluateChunked(const CostStepEvaluator& evaluator,
                                         const std::vector<Rigid3d>& poses,
                                         double lambda, int batch) {
  std::vector<CostAndStep> out;
  out.reserve(poses.size());
  for (size_t start = 0; start < poses.size(); start += batch) {
    const std::vector<Rigid3d> chunk(
        poses.begin() + start,
        poses.begin() +
            std::min(poses.size(), start + static_cast<size_t>(batch)));
    std::vector<CostAndStep> part = evaluator(chunk, lambda);
    REGNET_CHECK(part.size() == chunk.size())
        << "landscape evaluator returned " << part.size() << " results for "
        << chunk.size() << " poses";
    out.insert(out.end(), part.begin(), part.end());
  }
  return out;
}

}  // namespace

LandscapeSlice ComputeLandscapeSlice(const LandscapeGridSpec& spec,
                                     const Rigid3d& cam1_from_cam0_gt,
                                     const CostStepEvaluator& evaluator,
                                     double lambda) {
  spec.Check();
  LandscapeSlice slice;
  slice.spec = spec;
  const int n = spec.NumCells();
  slice.cost.assign(n, kNaN);
  slice.num_valid.assign(n, 0);
  slice.step.assign(n, Vector6d::Zero());
  std::vector<Rigid3d> poses(n);
  for (int cell = 0; cell < n; ++cell) {
    poses[cell] = PerturbLeft(spec.Delta(cell), cam1_from_cam0_gt);
  }
  const std::vector<CostAndStep> out =
      EvaluateChunked(evaluator, poses, lambda, 256);
  for (int cell = 0; cell < n; ++cell) {
    slice.num_valid[cell] = out[cell].num_valid;
    if (!out[cell].valid) continue;
    slice.cost[cell] = out[cell].cost;
    slice.step[cell] = out[cell].step;
  }
  return slice;
}

void BasinOptions::Check() const {
  REGNET_CHECK(iterations >= 0)
      << "basin iterations must be >= 0, got " << iterations;
  REGNET_CHECK(initial_lambda >= 0.0) << "basin lambda must be >= 0";
  REGNET_CHECK(lambda_up >= 1.0 && lambda_down > 0.0 && lambda_down <= 1.0)
      << "basin lambda factors must be up >= 1, down in (0, 1]";
  REGNET_CHECK(batch_size >= 1) << "basin batch size must be >= 1";
}

Basin ComputeBasin(
    const LandscapeGridSpec& spec, const Rigid3d& cam1_from_cam0_gt,
    const CostStepEvaluator& evaluator, const BasinOptions& options,
    const std::function<double(const Rigid3d&)>& reprojection_pct) {
  spec.Check();
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const int n = spec.NumCells();
  Basin basin;
  basin.spec = spec;
  basin.final_pose.resize(n);
  for (int cell = 0; cell < n; ++cell) {
    basin.final_pose[cell] = PerturbLeft(spec.Delta(cell), cam1_from_cam0_gt);
  }
  std::vector<double> lambda(n, options.initial_lambda);
  // The evaluation at each cell's current pose (cost, H, g); invalid = stuck.
  std::vector<CostAndStep> current = EvaluateChunked(
      evaluator, basin.final_pose, options.initial_lambda, options.batch_size);
  for (int it = 0; it < options.iterations; ++it) {
    std::vector<int> cells;
    std::vector<Rigid3d> proposals;
    for (int cell = 0; cell < n; ++cell) {
      if (!current[cell].valid) continue;
      const Vector6d step =
          DampedStep(current[cell].hessian, current[cell].gradient,
                     lambda[cell], options.damping);
      cells.push_back(cell);
      proposals.push_back(PerturbLeft(step, basin.final_pose[cell]));
    }
    if (cells.empty()) break;
    const std::vector<CostAndStep> next = EvaluateChunked(
        evaluator, proposals, options.initial_lambda, options.batch_size);
    for (size_t k = 0; k < cells.size(); ++k) {
      const int cell = cells[k];
      if (!options.adaptive) {
        basin.final_pose[cell] = proposals[k];
        current[cell] = next[k];
      } else if (next[k].valid && next[k].cost < current[cell].cost) {
        basin.final_pose[cell] = proposals[k];
        current[cell] = next[k];
        lambda[cell] *= options.lambda_down;
      } else {
        lambda[cell] = std::max(lambda[cell], 1e-12) * options.lambda_up;
      }
    }
  }
  basin.iterations_ms = std::chrono::duration<double, std::milli>(
                            std::chrono::steady_clock::now() - start)
                            .count();
  basin.initial_error_pct.resize(n);
  basin.final_error_pct.resize(n);
  for (int cell = 0; cell < n; ++cell) {
    basin.initial_error_pct[cell] =
        reprojection_pct(PerturbLeft(spec.Delta(cell), cam1_from_cam0_gt));
    basin.final_error_pct[cell] = reprojection_pct(basin.final_pose[cell]);
  }
  basin.time_ms = std::chrono::duration<double, std::milli>(
                      std::chrono::steady_clock::now() - start)
                      .count();
  return basin;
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

void WriteLandscapeCsv(
    const std::string& path, const LandscapeSlice& slice,
    const std::vector<std::pair<std::string, const LandscapeSlice*>>& steps,
    const std::vector<std::pair<std::string, const Basin*>>& basins,
    const std::string& cost_column) {
  const LandscapeGridSpec& s = slice.spec;
  std::ostringstream csv;
  csv.precision(9);
  for (size_t k = 0; k < s.axes.size(); ++k) {
    csv << PoseAxisName(s.axes[k]) << (IsRotationAxis(s.axes[k]) ? "_deg" : "")
        << ",";
  }
  csv << cost_column << ",num_valid";
  for (const auto& [name, st] : steps) {
    REGNET_CHECK(st->step.size() == slice.cost.size())
        << path << ": step slice '" << name << "' has a different grid";
    for (int a : s.axes) csv << ",step_" << PoseAxisName(a) << "_" << name;
  }
  if (!basins.empty()) csv << ",initial_reproj_pct";
  for (const auto& [name, b] : basins) {
    REGNET_CHECK(b->final_error_pct.size() == slice.cost.size())
        << path << ": basin '" << name << "' has a different grid";
    csv << ",final_reproj_pct_" << name;
  }
  csv << "\n";
  for (int cell = 0; cell < s.NumCells(); ++cell) {
    const Vector6d delta = s.Delta(cell);
    for (int a : s.axes) {
      csv << (IsRotationAxis(a) ? delta[a] * 180.0 / M_PI : delta[a]) << ",";
    }
    csv << slice.cost[cell] << "," << slice.num_valid[cell];
    for (const auto& [name, st] : steps) {
      for (int a : s.axes) {
        csv << ","
            << (IsRotationAxis(a) ? st->step[cell][a] * 180.0 / M_PI
                                  : st->step[cell][a]);
      }
    }
    if (!basins.empty())
      csv << "," << basins.front().second->initial_error_pct[cell];
    for (const auto& [name, b] : basins) csv << "," << b->final_error_pct[cell];
    csv << "\n";
  }
  WriteFileAtomic(path, csv.str());
}

}  // namespace regnet
