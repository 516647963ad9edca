#include "viz/pair_warp.h"

#include <gtest/gtest.h>

#include "core/util/check.h"
#include "tests/viz/synthetic_pair.h"
#include "tests/viz/viz_test_util.h"
#include "viz/figure.h"

namespace regnet {
namespace {

TEST(PairWarpTest, GroundTruthWarpReproducesI1) {
  const ImagePair pair = test::SyntheticPlanePair();
  const WarpedTarget gt = WarpTargetIntoSource(pair, pair.cam1_from_cam0());
  const WarpedTarget identity = WarpTargetIntoSource(pair, Rigid3d::Identity());
  EXPECT_GT(gt.num_valid, pair.v0.image.width() * pair.v0.image.height() / 2);
  EXPECT_LT(gt.mean_error, 0.01);
  EXPECT_GT(identity.mean_error, 5 * gt.mean_error);
  // Invalid pixels are NaN in the error and black in the image.
  int nan = 0;
  for (float e : gt.error.vector()) nan += std::isnan(e);
  EXPECT_EQ(nan, pair.v0.image.width() * pair.v0.image.height() - gt.num_valid);
}

TEST(PairWarpTest, NeedsDepth) {
  ImagePair pair = test::SyntheticPlanePair();
  pair.v0.depth = ImageF();
  EXPECT_THROW(WarpTargetIntoSource(pair, Rigid3d::Identity()), Error);
  EXPECT_THROW(
      WarpTargetIntoSource(pair, Rigid3d::Identity(), ImageF(3, 3, 1, 1.f)),
      Error);
}

// The figure's error map is dark where the two images agree.
TEST(PairWarpTest, ErrorMapPanelIsDarkWhereImagesAgree) {
  REGNET_REQUIRE_DISPLAY();
  const ImagePair pair = test::SyntheticPlanePair();
  const WarpedTarget gt = WarpTargetIntoSource(pair, pair.cam1_from_cam0());
  Rigid3d off = pair.cam1_from_cam0();
  off.translation.x() += 0.15;
  const WarpedTarget wrong = WarpTargetIntoSource(pair, off);
  Figure figure;
  figure.panels.push_back(ImagePanel::Scalar("gt", gt.error, ColorMap::kInferno,
                                             0.0, 0.5, "error"));
  figure.panels.push_back(ImagePanel::Scalar(
      "wrong", wrong.error, ColorMap::kInferno, 0.0, 0.5, "error"));
  const FigureRender render = RenderFigure(figure);
  test::KeepForInspection(render.image, "error_maps");
  // Compare the centre of both panels (where both warps are valid).
  auto centre = [&](const PixelRect& r) {
    return test::MeanBrightness(render.image, r.x + r.width / 4,
                                r.y + r.height / 4, r.width / 2, r.height / 2);
  };
  const double dark = centre(render.image_rects[0]);
  const double bright = centre(render.image_rects[1]);
  EXPECT_LT(dark, 25.0);
  EXPECT_GT(bright, dark + 25.0);
  EXPECT_DOUBLE_EQ(render.color_bar_ranges[0][1], 0.5);
}

}  // namespace
}  // namespace regnet
