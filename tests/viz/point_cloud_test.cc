#include "viz/point_cloud.h"

#include <gtest/gtest.h>

#include "core/util/check.h"
#include "tests/test_util.h"
#include "tests/viz/synthetic_pair.h"
#include "tests/viz/viz_test_util.h"

namespace regnet {
namespace {

TEST(PointCloudTest, BackProjectsValidPixelsWithStride) {
  ImagePair pair = test::SyntheticPlanePair(80, 60);
  BackProjectOptions o;
  o.stride = 2;
  PointCloud cloud = BackProjectView(pair.v0.image, pair.v0.depth,
                                     pair.v0.camera, Rigid3d::Identity(), o);
  EXPECT_EQ(cloud.size(), 40u * 30u);
  // Invalid depth is skipped.
  pair.v0.depth.at(0, 0) = 0.0f;
  pair.v0.depth.at(2, 0) = std::nanf("");
  cloud = BackProjectView(pair.v0.image, pair.v0.depth, pair.v0.camera,
                          Rigid3d::Identity(), o);
  EXPECT_EQ(cloud.size(), 40u * 30u - 2);
  // All points lie on the plane z = 2 of v0's frame.
  for (const auto& p : cloud.points) EXPECT_NEAR(p.z(), 2.0f, 1e-4f);
}

TEST(PointCloudTest, GroundTruthMovesV1OntoV0sPlane) {
  const ImagePair pair = test::SyntheticPlanePair(80, 60);
  const PointCloud moved =
      BackProjectView(pair.v1.image, pair.v1.depth, pair.v1.camera,
                      pair.cam1_from_cam0().Inverse(), BackProjectOptions());
  for (const auto& p : moved.points) ASSERT_NEAR(p.z(), 2.0f, 1e-4f);
  BackProjectOptions tinted;
  tinted.tint_weight = 1.0;
  tinted.tint = {1, 2, 3};
  const PointCloud t =
      BackProjectView(pair.v1.image, pair.v1.depth, pair.v1.camera,
                      Rigid3d::Identity(), tinted);
  EXPECT_EQ(t.colors[5], (Rgb8{1, 2, 3}));
  tinted.tint_weight = 2.0;
  EXPECT_THROW(tinted.Check(), Error);
}

TEST(PointCloudTest, PlyRoundTrip) {
  const ImagePair pair = test::SyntheticPlanePair(20, 10);
  const PointCloud cloud = BackProjectView(pair.v0.image, pair.v0.depth,
                                           pair.v0.camera, Rigid3d::Identity());
  const std::string path = test::MakeTempDir("regnet_ply") + "/c.ply";
  WritePly(cloud, path);
  const PointCloud back = ReadPly(path);
  ASSERT_EQ(back.size(), 200u);
  EXPECT_EQ(back.points[17], cloud.points[17]);
  EXPECT_EQ(back.colors[17], cloud.colors[17]);
  EXPECT_THROW(ReadPly(path + ".missing"), Error);
}

TEST(PointCloudTest, RendersExpectedNumberOfPoints) {
  REGNET_REQUIRE_DISPLAY();
  const ImagePair pair = test::SyntheticPlanePair(80, 60);
  PointCloud cloud = BackProjectView(pair.v0.image, pair.v0.depth,
                                     pair.v0.camera, Rigid3d::Identity());
  cloud.Append(BackProjectView(pair.v1.image, pair.v1.depth, pair.v1.camera,
                               pair.cam1_from_cam0().Inverse()));
  PointCloudViewOptions view;
  view.width = 320;
  view.height = 240;
  view.azimuth_deg = 25.0;
  view.title = "plane";
  const PointCloudRender render = RenderPointCloud(cloud, view);
  test::KeepForInspection(render.image, "point_cloud");
  EXPECT_EQ(render.num_points, 2u * 80u * 60u);
  EXPECT_EQ(render.image.width(), 320);
  EXPECT_GT(test::CountColors(render.image), 50u)
      << "the cloud render looks blank";
  // The plane fills the view centre: it is not the white background there.
  EXPECT_LT(test::MeanBrightness(render.image, 150, 110, 20, 20), 250.0);
  EXPECT_THROW(RenderPointCloud(PointCloud(), view), Error);
}

// The number of pixels within a few levels of `c`.
int CountColor(const ImageRgb8& image, const Rgb8& c) {
  int n = 0;
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      n += std::abs(image.at(x, y, 0) - c[0]) < 8 &&
           std::abs(image.at(x, y, 1) - c[1]) < 8 &&
           std::abs(image.at(x, y, 2) - c[2]) < 8;
    }
  }
  return n;
}

TEST(PointCloudTest, OverviewShowsBothCloudsAndFrusta) {
  REGNET_REQUIRE_DISPLAY();
  const ImagePair pair = test::SyntheticPlanePair(80, 60);
  BackProjectOptions source, target;
  source.tint_weight = target.tint_weight = 1.0;
  source.tint = kSourceCloudColor;
  target.tint = kTargetCloudColor;
  source.stride = target.stride = 4;
  PointCloud cloud =
      BackProjectView(pair.v0.image, pair.v0.depth, pair.v0.camera,
                      Rigid3d::Identity(), source);
  cloud.Append(BackProjectView(pair.v1.image, pair.v1.depth, pair.v1.camera,
                               pair.cam1_from_cam0().Inverse(), target));
  PointCloudViewOptions view;
  view.width = 320;
  view.height = 240;
  view.viewpoint = CloudViewpoint::kOverview;
  view.elevation_deg = 30.0;
  // Frusta in black so they are told apart from the clouds.
  const Rgb8 black = {0, 0, 0};
  view.frusta = {
      {pair.v0.camera, 80, 60, Rigid3d::Identity(), 0.3, black},
      {pair.v1.camera, 80, 60, pair.cam1_from_cam0().Inverse(), 0.3, black}};
  const ImageRgb8 image = RenderPointCloud(cloud, view).image;
  test::KeepForInspection(image, "point_cloud_overview");
  EXPECT_GT(CountColor(image, kSourceCloudColor), 30);
  EXPECT_GT(CountColor(image, kTargetCloudColor), 30);
  EXPECT_GT(CountColor(image, black), 30) << "no frustum is in view";
  // Without frusta there is nothing black.
  view.frusta.clear();
  EXPECT_EQ(CountColor(RenderPointCloud(cloud, view).image, black), 0);
}

TEST(PointCloudTest, WritesPdfAndSvg) {
  REGNET_REQUIRE_DISPLAY();
  const ImagePair pair = test::SyntheticPlanePair(40, 30);
  const PointCloud cloud = BackProjectView(pair.v0.image, pair.v0.depth,
                                           pair.v0.camera, Rigid3d::Identity());
  PointCloudViewOptions view;
  view.width = 200;
  view.height = 150;
  view.title = "cloud title";
  FigureOutputOptions output;
  output.formats = ParseFigureFormats("pdf,svg");
  const std::string dir = test::MakeTempDir("regnet_cloud_vector");
  WritePointCloudView(cloud, view, output, dir + "/c.png");
  EXPECT_GT(test::CountColors(test::RenderPdfPage(dir + "/c.pdf")), 10u);
  EXPECT_NE(test::SvgTexts(dir + "/c.svg").find("cloud title"),
            std::string::npos);
}

}  // namespace
}  // namespace regnet
