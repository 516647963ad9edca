#include "viz/landscape.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/eval/metrics.h"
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
  const PhotometricProblem problem(pair, options);
  const LandscapeGridSpec spec = RxTzSpec(9);
  const CostStepEvaluator eval = PhotometricEvaluator(&problem, 0);
  const LandscapeSlice slice =
      ComputeLandscapeSlice(spec, pair.cam1_from_cam0(), eval, 1e-3);
  ASSERT_EQ(slice.cost.size(), 81u);
  EXPECT_EQ(slice.MinCostCell(), spec.GroundTruthCell());
  // Steps next to the minimum point back towards it along the sliced axes.
  const auto steps = ProjectedSteps(slice);
  EXPECT_LT(steps[spec.CellIndex(6, 4)][0], 0.0);
  EXPECT_GT(steps[spec.CellIndex(2, 4)][0], 0.0);
  EXPECT_LT(steps[spec.CellIndex(4, 6)][1], 0.0);
  // The host-side damped step (what the basin uses) equals the engine's.
  const std::vector<CostAndStep> at =
      eval({PerturbLeft(spec.Delta(3), pair.cam1_from_cam0())}, 0.1);
  ASSERT_TRUE(at[0].valid);
  EXPECT_LT((DampedStep(at[0].hessian, at[0].gradient, 0.1, options.damping) -
             at[0].step)
                .norm(),
            1e-6 * (1.0 + at[0].step.norm()));

  BasinOptions bo;
  bo.iterations = 5;
  const Basin basin = ComputeBasin(
      spec, pair.cam1_from_cam0(), eval, bo, [&](const Rigid3d& pose) {
        return ReprojectionErrorPercent(pair, pose);
      });
  ASSERT_EQ(basin.final_error_pct.size(), 81u);
  EXPECT_LT(basin.final_error_pct[spec.GroundTruthCell()], 0.2);
  int improved = 0;
  for (int c = 0; c < 81; ++c) {
    improved += basin.final_error_pct[c] < basin.initial_error_pct[c];
  }
  EXPECT_GT(improved, 60);

  const std::string path = test::MakeTempDir("regnet_landscape") + "/l.csv";
  WriteLandscapeCsv(path, slice, {{"numerical", &slice}},
                    {{"numerical", &basin}});
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header,
            "rx_deg,tz,cost,num_valid,step_rx_numerical,step_tz_numerical,"
            "initial_reproj_pct,final_reproj_pct_numerical");
  int rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, 81);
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
