#include "viz/landscape.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "core/eval/metrics.h"
#include "core/solver/lm_strategy.h"
#include "core/solver/photometric_host_solver.h"
#include "core/solver/photometric_pyramid.h"
#include "core/util/check.h"
#include "tests/test_util.h"
#include "tests/viz/synthetic_pair.h"
#include "tests/viz/viz_test_util.h"
#include "viz/surface.h"

namespace regnet {
namespace {

LandscapeGridSpec RxTzSpec(int grid) {
  LandscapeGridSpec spec;
  spec.axes = {kRx, kTz};
  spec.half_ranges = {3.0 * M_PI / 180.0, 0.1};
  spec.grid = grid;
  return spec;
}

TEST(LandscapeTest, GridSpec) {
  LandscapeGridSpec spec = RxTzSpec(5);
  EXPECT_EQ(spec.NumCells(), 25);
  EXPECT_EQ(spec.GroundTruthCell(), 12);
  EXPECT_DOUBLE_EQ(spec.Delta(12).norm(), 0.0);
  const Vector6d d = spec.Delta(spec.CellIndex(4, 0));
  EXPECT_DOUBLE_EQ(d[kRx], 3.0 * M_PI / 180.0);
  EXPECT_DOUBLE_EQ(d[kTz], -0.1);
  EXPECT_EQ(ParsePoseAxis("ty"), kTy);
  EXPECT_THROW(ParsePoseAxis("yaw"), Error);
  spec.axes = {kRx, kRx};
  EXPECT_THROW(spec.Check(), Error);
}

TEST(LandscapeTest, MinimumAtGroundTruthAndBasinConverges) {
  const ImagePair pair = test::SyntheticPlanePair();
  RegistrationOptions options;
  options.num_levels = 1;
  options.initial_lambda = 1e-3;
  const PhotometricProblem problem(pair, options);
  LandscapeProblem lp;
  lp.cam1_from_cam0_gt = pair.cam1_from_cam0();
  lp.jacobians = {PhotometricLandscapeJacobian(&problem, 0)};
  const ReprojectionErrorEvaluator reprojection(pair);
  lp.reprojection_pct = [&](const std::vector<Rigid3d>& poses) {
    return reprojection.Percent(poses, 2);
  };
  LandscapeOptions lo;
  lo.spec = RxTzSpec(9);
  lo.lambda = 1e-3;
  const LandscapeGridSpec& spec = lo.spec;
  const LandscapeResult result = ComputeLandscape(lp, lo);
  ASSERT_EQ(result.runs.size(), 1u);
  const LandscapeSlice& slice = result.cost();
  ASSERT_EQ(slice.cost.size(), 81u);
  EXPECT_EQ(slice.MinCostCell(), spec.GroundTruthCell());
  // Steps next to the minimum point back towards it along the sliced axes.
  const auto steps = ProjectedSteps(slice);
  EXPECT_LT(steps[spec.CellIndex(6, 4)][0], 0.0);
  EXPECT_GT(steps[spec.CellIndex(2, 4)][0], 0.0);
  EXPECT_LT(steps[spec.CellIndex(4, 6)][1], 0.0);
  // The step field is the LM strategy's damped step of the engine's H and g.
  const std::vector<CostAndStep> at = lp.jacobians[0].evaluate(
      {PerturbLeft(spec.Delta(3), pair.cam1_from_cam0())}, 0.1);
  ASSERT_TRUE(at[0].valid);
  EXPECT_EQ(DampedStep(at[0].hessian, at[0].gradient, 0.1, options.damping),
            at[0].step);

  ASSERT_TRUE(result.has_basin);
  const Basin& basin = result.runs[0].basin;
  ASSERT_EQ(basin.final_error_pct.size(), 81u);
  EXPECT_LT(basin.final_error_pct[spec.GroundTruthCell()], 0.2);
  int improved = 0;
  for (int c = 0; c < 81; ++c) {
    improved += basin.final_error_pct[c] < basin.initial_error_pct[c];
  }
  EXPECT_GT(improved, 60);

  const std::string path = test::MakeTempDir("regnet_landscape") + "/l.csv";
  WriteLandscapeCsv(path, result);
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header,
            "rx_deg,tz,cost,num_valid,step_rx_numerical,step_tz_numerical,"
            "initial_reproj_pct,final_reproj_pct_numerical");
  int rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, 81);

  // Without the basin: no basin columns.
  lo.basin = false;
  const LandscapeResult no_basin = ComputeLandscape(lp, lo);
  EXPECT_FALSE(no_basin.has_basin);
  EXPECT_EQ(no_basin.cost().cost, slice.cost);
  WriteLandscapeCsv(path, no_basin, "photometric_cost");
  std::ifstream in2(path);
  std::getline(in2, header);
  EXPECT_EQ(header,
            "rx_deg,tz,photometric_cost,num_valid,step_rx_numerical,"
            "step_tz_numerical");
}

// Every basin cell ends exactly where the registration's solver ends from
// that start with the same options: PhotometricProblem::Solve on a one-level
// problem, and a host solver built on the sliced level of a deeper pyramid.
TEST(LandscapeTest, BasinEndsWhereTheSolverEnds) {
  const ImagePair pair = test::SyntheticPlanePair();
  const LandscapeGridSpec spec = RxTzSpec(5);
  const ReprojectionErrorEvaluator evaluator(pair);
  const auto reprojection = [&](const std::vector<Rigid3d>& poses) {
    return evaluator.Percent(poses, 1);
  };
  for (bool adaptive : {true, false}) {
    RegistrationOptions options;
    options.num_levels = 1;
    options.iterations_per_level = 4;
    options.initial_lambda = 1e-2;
    options.adaptive_lambda = adaptive;
    const PhotometricProblem problem(pair, options);
    const Basin basin =
        ComputeBasin(spec, pair.cam1_from_cam0(),
                     PhotometricBasinSolver(&problem, 0), reprojection, 7);
    int moved = 0;
    for (int cell = 0; cell < spec.NumCells(); ++cell) {
      const Rigid3d start =
          PerturbLeft(spec.Delta(cell), pair.cam1_from_cam0());
      const Rigid3d solved = problem.Solve(start, nullptr);
      EXPECT_EQ(basin.final_pose[cell].ToMatrix(), solved.ToMatrix())
          << "cell " << cell << (adaptive ? " adaptive" : " fixed");
      moved += basin.final_pose[cell].ToMatrix() != start.ToMatrix();
    }
    EXPECT_GT(moved, spec.NumCells() / 2);
  }

  RegistrationOptions options;
  options.num_levels = 3;
  options.iterations_per_level = 3;
  const PhotometricProblem problem(pair, options);
  constexpr int kLevel = 1;
  const std::vector<PhotometricLevel> pyramid =
      BuildPhotometricPyramid(pair, options.num_levels, 0, 0);
  const PhotometricHostSolver alone({pyramid[kLevel]}, options);
  const Basin basin =
      ComputeBasin(spec, pair.cam1_from_cam0(),
                   PhotometricBasinSolver(&problem, kLevel), reprojection);
  for (int cell = 0; cell < spec.NumCells(); ++cell) {
    const Rigid3d start = PerturbLeft(spec.Delta(cell), pair.cam1_from_cam0());
    EXPECT_EQ(basin.final_pose[cell].ToMatrix(),
              alone.Solve(start, nullptr).ToMatrix())
        << "cell " << cell;
  }
}

// The batched landscape (cells spread over threads, solver calls of
// batch_size starts, one reprojection pass over all poses) gives cell by cell
// what the one-pose calls give, bitwise, and so the same CSV.
TEST(LandscapeTest, BatchedEqualsPerCellEvaluation) {
  const ImagePair pair = test::SyntheticPlanePair();
  RegistrationOptions options;
  options.num_levels = 2;
  options.iterations_per_level = 3;
  options.initial_lambda = 1e-2;
  options.num_threads = 2;
  const PhotometricProblem problem(pair, options);
  constexpr int kLevel = 1;
  const ReprojectionErrorEvaluator reprojection(pair);
  LandscapeProblem lp;
  lp.cam1_from_cam0_gt = pair.cam1_from_cam0();
  lp.jacobians = {PhotometricLandscapeJacobian(&problem, kLevel)};
  lp.reprojection_pct = [&](const std::vector<Rigid3d>& poses) {
    return reprojection.Percent(poses, 2);
  };
  LandscapeOptions lo;
  lo.spec = RxTzSpec(5);
  lo.spec.half_ranges = {12.0 * M_PI / 180.0, 0.4};
  lo.lambda = 1e-2;
  lo.batch_size = 7;
  const LandscapeResult batched = ComputeLandscape(lp, lo);

  LandscapeResult per_cell;
  per_cell.spec = lo.spec;
  per_cell.has_basin = true;
  LandscapeRun run;
  run.name = "numerical";
  run.slice.spec = run.basin.spec = lo.spec;
  int moved = 0;
  for (int cell = 0; cell < lo.spec.NumCells(); ++cell) {
    const Rigid3d start =
        PerturbLeft(lo.spec.Delta(cell), pair.cam1_from_cam0());
    const CostAndStep at = problem.Evaluate(start, kLevel, lo.lambda);
    run.slice.cost.push_back(at.valid ? at.cost : NAN);
    run.slice.num_valid.push_back(at.num_valid);
    run.slice.step.push_back(at.valid ? at.step : Vector6d::Zero());
    const Rigid3d end = problem.SolveLevel(start, kLevel, nullptr);
    run.basin.final_pose.push_back(end);
    run.basin.initial_error_pct.push_back(
        ReprojectionErrorPercent(pair, start));
    run.basin.final_error_pct.push_back(ReprojectionErrorPercent(pair, end));
    moved += end.ToMatrix() != start.ToMatrix();
  }
  per_cell.runs.push_back(run);
  EXPECT_GT(moved, lo.spec.NumCells() / 2);

  const LandscapeRun& b = batched.runs.at(0);
  for (int cell = 0; cell < lo.spec.NumCells(); ++cell) {
    SCOPED_TRACE("cell " + std::to_string(cell));
    EXPECT_EQ(b.slice.num_valid[cell], run.slice.num_valid[cell]);
    EXPECT_EQ(std::isnan(b.slice.cost[cell]), std::isnan(run.slice.cost[cell]));
    if (!std::isnan(run.slice.cost[cell]))
      EXPECT_EQ(b.slice.cost[cell], run.slice.cost[cell]);
    EXPECT_EQ(b.slice.step[cell], run.slice.step[cell]);
    EXPECT_EQ(b.basin.final_pose[cell].ToMatrix(),
              run.basin.final_pose[cell].ToMatrix());
    EXPECT_EQ(b.basin.initial_error_pct[cell],
              run.basin.initial_error_pct[cell]);
    EXPECT_EQ(b.basin.final_error_pct[cell], run.basin.final_error_pct[cell]);
  }
  const std::string dir = test::MakeTempDir("regnet_landscape_batched");
  WriteLandscapeCsv(dir + "/batched.csv", batched);
  WriteLandscapeCsv(dir + "/per_cell.csv", per_cell);
  std::ifstream a(dir + "/batched.csv"), c(dir + "/per_cell.csv");
  const std::string text_a((std::istreambuf_iterator<char>(a)),
                           std::istreambuf_iterator<char>());
  const std::string text_c((std::istreambuf_iterator<char>(c)),
                           std::istreambuf_iterator<char>());
  EXPECT_FALSE(text_a.empty());
  EXPECT_EQ(text_a, text_c);
}

TEST(LandscapeTest, OptionsCheckRejectsBadValues) {
  LandscapeOptions o;
  EXPECT_NO_THROW(o.Check());
  o.batch_size = 0;
  EXPECT_THROW(o.Check(), Error);
  o = LandscapeOptions();
  o.lambda = -1.0;
  EXPECT_THROW(o.Check(), Error);
  o = LandscapeOptions();
  o.spec.grid = 1;
  EXPECT_THROW(o.Check(), Error);
}

TEST(LandscapeTest, SurfaceRendersTheGrid) {
  REGNET_REQUIRE_DISPLAY();
  SurfaceSpec s;
  s.nx = 11;
  s.ny = 9;
  for (int j = 0; j < s.ny; ++j) {
    for (int i = 0; i < s.nx; ++i)
      s.values.push_back((i - 5) * (i - 5) + (j - 4) * (j - 4));
  }
  s.values[0] = NAN;
  s.title = "bowl";
  s.width = 320;
  s.height = 240;
  const SurfaceRender r = RenderSurface(s);
  test::KeepForInspection(r.image, "surface");
  EXPECT_EQ(r.num_cells, 10 * 8 - 1);
  EXPECT_DOUBLE_EQ(r.value_range[0], 0.0);
  EXPECT_DOUBLE_EQ(r.value_range[1], 41.0);
  EXPECT_GT(test::CountColors(r.image), 50u);
}

}  // namespace
}  // namespace regnet
