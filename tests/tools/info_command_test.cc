#include "tools/info_command.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/util/check.h"
#include "loaders/io/dataset.h"
#include "tests/test_util.h"
#include "tests/tools/command_test_util.h"
#include "tests/tools/synthetic_file.h"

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
  const test::CommandOutput json = test::RunCommand({"info", path, "--json"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const nlohmann::json j = nlohmann::json::parse(json.out);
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
  const test::CommandOutput text = test::RunCommand({"info", path});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("only"), std::string::npos);
  EXPECT_NE(text.out.find("total: 1 pairs"), std::string::npos) << text.out;
}

TEST(InfoCommand, CallableWithOptions) {
  InfoCommandOptions options;
  options.path = test::WriteSyntheticFile(
      test::MakeTempDir("info_command") + "/s.h5", 32, 24, 1, 2);
  options.jobs = 2;
  const test::CommandOutput text = test::CaptureOutput([&]() {
    InfoCommand(options);
    return 0;
  });
  EXPECT_NE(text.out.find("total: 2 pairs"), std::string::npos) << text.out;
  options.json = true;
  const test::CommandOutput json = test::CaptureOutput([&]() {
    InfoCommand(options);
    return 0;
  });
  EXPECT_EQ(nlohmann::json::parse(json.out)["pairs"].size(), 2u);
}

TEST(InfoCommandOptions, CheckRefusesBadValues) {
  InfoCommandOptions options;
  options.path = "data.h5";
  EXPECT_NO_THROW(options.Check());
  InfoCommandOptions bad = options;
  bad.jobs = 0;
  test::ExpectRefused(bad, "--jobs");
  bad = options;
  bad.dataset.tum_stride = 0;
  test::ExpectRefused(bad, "--tum-stride");
  // The command checks before it opens anything.
  EXPECT_THROW(InfoCommand(bad), Error);
}

}  // namespace
}  // namespace regnet
