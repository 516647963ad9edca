#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "loaders/io/dataset.h"
#include "tests/test_util.h"
#include "tools/commands.h"

namespace regnet {
namespace {

TEST(InfoCommand, JsonDescribesEveryPair) {
  const std::string path = test::MakeTempDir() + "/i.h5";
  ImagePair p;
  p.name = "only";
  p.v0.image = ImageRgb8(20, 10, 3, 100);
  p.v0.depth = ImageF(20, 10, 1, 2.f);
  for (int x = 0; x < 5; ++x) p.v0.depth.at(x, 0) = 0.f;  // 5 of 200 invalid
  p.v0.camera.fx = 15;
  p.v0.camera.fy = 16;
  p.v0.camera.cx = 10;
  p.v0.camera.cy = 5;
  p.v1 = p.v0;
  p.v1.cam_from_world.rotation =
      Eigen::AngleAxisd(10.0 * M_PI / 180, Eigen::Vector3d::UnitY())
          .toRotationMatrix();
  p.v1.cam_from_world.translation = Eigen::Vector3d(0.5, 0, 0);
  {
    auto w = CreatePairWriter(path);
    w->Write(p);
    w->Commit();
  }
  std::vector<std::string> args = {"info", path, "--json"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  testing::internal::CaptureStdout();
  ASSERT_EQ(RunInfo(3, argv.data()), 0);
  const nlohmann::json j =
      nlohmann::json::parse(testing::internal::GetCapturedStdout());
  ASSERT_EQ(j.size(), 1u);
  ASSERT_EQ(j.at("pairs").size(), 1u);
  const auto& q = j["pairs"][0];
  EXPECT_EQ(q.size(), 10u);  // exactly the documented keys
  EXPECT_EQ(q["name"], "only");
  EXPECT_EQ(q["width"], 20);
  EXPECT_EQ(q["height"], 10);
  EXPECT_EQ(q["fx"], 15.0);
  EXPECT_EQ(q["fy"], 16.0);
  EXPECT_EQ(q["cx"], 10.0);
  EXPECT_EQ(q["cy"], 5.0);
  EXPECT_NEAR(q["valid_depth_fraction"].get<double>(), 195.0 / 200.0, 1e-12);
  EXPECT_NEAR(q["rotation_deg"].get<double>(), 10.0, 1e-9);
  EXPECT_NEAR(q["translation"][0].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(q["translation"][1].get<double>(), 0.0, 1e-12);

  // The text form names the pair and the totals.
  args = {"info", path};
  argv.clear();
  for (auto& a : args) argv.push_back(a.data());
  testing::internal::CaptureStdout();
  ASSERT_EQ(RunInfo(2, argv.data()), 0);
  const std::string text = testing::internal::GetCapturedStdout();
  EXPECT_NE(text.find("only"), std::string::npos);
  EXPECT_NE(text.find("total: 1 pairs"), std::string::npos) << text;
}

}  // namespace
}  // namespace regnet
