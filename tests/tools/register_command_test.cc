#include "tools/register_command.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/eval/metrics.h"
#include "core/util/check.h"
#include "loaders/io/dataset.h"
#include "loaders/io/tum_dataset.h"
#include "loaders/synth/synth_generator.h"
#include "tests/test_util.h"
#include "tests/tools/command_test_util.h"
#include "tests/tools/synthetic_file.h"

namespace regnet {
namespace {

int Register(std::vector<std::string> args, std::string* out = nullptr) {
  args.insert(args.begin(), "register");
  const test::CommandOutput run = test::RunCommand(args);
  if (out) *out = run.out;
  return run.exit_code;
}

// Three small synthetic pairs with ground-truth depth, written once.
const std::string& SyntheticData() {
  static const std::string path = test::WriteSyntheticFile(
      test::MakeTempDir("register_command") + "/s.h5", 128, 96, 3, 3);
  return path;
}

TEST(RegisterCommand, JsonHasEveryFieldPerPair) {
  std::string out;
  ASSERT_EQ(Register({SyntheticData(), "--method", "opencv-rgbd", "--init",
                      "distorted:5,0.05,3", "--json", "--quiet"},
                     &out),
            0);
  const nlohmann::json doc = nlohmann::json::parse(out);
  ASSERT_EQ(doc["pairs"].size(), 3u);
  EXPECT_EQ(doc["method"], "opencv-rgbd");
  const auto names = OpenDataset(SyntheticData())->PairNames();
  for (size_t i = 0; i < 3; ++i) {
    const nlohmann::json& p = doc["pairs"][i];
    EXPECT_EQ(p["name"], names[i]);
    EXPECT_EQ(p["method"], "opencv-rgbd");
    for (const char* key :
         {"rotation_error_deg", "translation_error_deg",
          "reprojection_error_initial", "reprojection_error_final", "time_ms",
          "termination", "message"}) {
      EXPECT_TRUE(p.contains(key)) << key;
    }
    // R is a rotation, t a 3-vector.
    Eigen::Matrix3d r;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) r(a, b) = p["R"][a][b].get<double>();
    EXPECT_TRUE((r.transpose() * r).isIdentity(1e-6));
    EXPECT_EQ(p["t"].size(), 3u);
    // A distorted start has a positive initial error.
    EXPECT_GT(p["reprojection_error_initial"].get<double>(), 0.0);
    EXPECT_GT(p["rotation_error_initial_deg"].get<double>(), 0.0);
  }
}

TEST(RegisterCommand, ReportsOnlyTheSizeThatWasUsed) {
  std::string out;
  ASSERT_EQ(Register({SyntheticData(), "--method", "sift", "--json", "--quiet"},
                     &out),
            0);
  nlohmann::json doc = nlohmann::json::parse(out);
  EXPECT_TRUE(doc["width"].is_null()) << "no --size: each pair's stored size";
  EXPECT_TRUE(doc["height"].is_null());
  ASSERT_EQ(Register({SyntheticData(), "--method", "sift", "--size", "64x48",
                      "--json", "--quiet"},
                     &out),
            0);
  doc = nlohmann::json::parse(out);
  EXPECT_EQ(doc["width"], 64);
  EXPECT_EQ(doc["height"], 48);
  // The learned methods register at their model's size: --size is refused
  // rather than reported.
  for (const char* method : {"regnet", "sift-pnp+regnet-nj"}) {
    const test::CommandOutput run =
        test::RunCommand({"register", SyntheticData(), "--method", method,
                          "--size", "100000x100000"});
    EXPECT_EQ(run.exit_code, 1);
    EXPECT_NE(run.err.find("--size"), std::string::npos) << run.err;
  }
  const test::CommandOutput learned =
      test::RunCommand({"register", SyntheticData(), "--method", "regnet",
                        "--size", "64x48", "--model", "m.pt"});
  EXPECT_NE(learned.err.find("--size does not apply to method 'regnet'"),
            std::string::npos)
      << learned.err;
  // conventional at an impossible size: a clear refusal, not std::bad_alloc.
  const test::CommandOutput huge =
      test::RunCommand({"register", SyntheticData(), "--method", "conventional",
                        "--size", "100000x100000"});
  EXPECT_EQ(huge.exit_code, 1);
  EXPECT_NE(huge.err.find("--size 100000x100000 is too large"),
            std::string::npos)
      << huge.err;
}

TEST(RegisterCommand, SameSeedSameStartAndPairSelection) {
  std::string a, b, c;
  ASSERT_EQ(Register({SyntheticData(), "--method", "sift", "--init",
                      "distorted:paper,4", "--json"},
                     &a),
            0);
  ASSERT_EQ(Register({SyntheticData(), "--method", "sift", "--init",
                      "distorted:paper,4", "--json"},
                     &b),
            0);
  const auto ja = nlohmann::json::parse(a), jb = nlohmann::json::parse(b);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(ja["pairs"][i]["reprojection_error_initial"],
              jb["pairs"][i]["reprojection_error_initial"]);
  }
  const std::string second = ja["pairs"][1]["name"];
  ASSERT_EQ(Register({SyntheticData(), "--method", "sift", "--init",
                      "distorted:paper,4", "--pair", second, "--json"},
                     &c),
            0);
  const auto jc = nlohmann::json::parse(c);
  ASSERT_EQ(jc["pairs"].size(), 1u);
  EXPECT_EQ(jc["pairs"][0]["name"], second);
  // Trial seeds depend on the pair's name, not its position in the run.
  EXPECT_EQ(jc["pairs"][0]["reprojection_error_initial"],
            ja["pairs"][1]["reprojection_error_initial"]);
}

TEST(RegisterCommand, TableAndIdentityStart) {
  std::string out;
  ASSERT_EQ(Register({SyntheticData(), "--method", "open3d", "--size", "64x48"},
                     &out),
            0);
  EXPECT_NE(out.find("reproj0 %"), std::string::npos) << out;
  EXPECT_NE(out.find("3 pairs, method open3d, init identity"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("success (< 5 %)"), std::string::npos) << out;
}

// --max-points reaches conventional (a small budget still registers, with
// other poses) and the JSON records it.
TEST(RegisterCommand, MaxPointsIsConventionalsPointBudget) {
  std::string dense, sparse;
  const std::vector<std::string> common = {SyntheticData(),     "--method",
                                           "conventional",      "--init",
                                           "distorted:paper,2", "--json"};
  auto with = [&](const std::string& points, std::string* out) {
    std::vector<std::string> args = common;
    args.insert(args.end(), {"--max-points", points});
    return Register(args, out);
  };
  ASSERT_EQ(with("0", &dense), 0);
  // 128x96: 352 of the 12288 pixels at the finest level, 192 at the coarsest.
  ASSERT_EQ(with("400", &sparse), 0);
  const auto jd = nlohmann::json::parse(dense);
  const auto js = nlohmann::json::parse(sparse);
  EXPECT_EQ(jd["conventional_max_points"], 0);
  EXPECT_EQ(js["conventional_max_points"], 400);
  bool differs = false;
  for (size_t i = 0; i < jd["pairs"].size(); ++i) {
    const auto& d = jd["pairs"][i];
    const auto& s = js["pairs"][i];
    EXPECT_EQ(d["reprojection_error_initial"], s["reprojection_error_initial"]);
    EXPECT_NE(s["termination"], "too_few_valid_pixels") << s["message"];
    EXPECT_LT(s["reprojection_error_final"].get<double>(),
              s["reprojection_error_initial"].get<double>());
    differs = differs || d["t"] != s["t"];
  }
  EXPECT_TRUE(differs) << "400 points per level gave the same poses as all";
  // Other methods do not record it; a negative budget or one below the 32
  // valid pixels a level needs is refused.
  std::string sift;
  ASSERT_EQ(Register({SyntheticData(), "--method", "sift", "--json"}, &sift),
            0);
  EXPECT_FALSE(nlohmann::json::parse(sift).contains("conventional_max_points"));
  EXPECT_NE(with("-5", nullptr), 0);
  EXPECT_NE(with("10", nullptr), 0);
}

TEST(RegisterCommand, BadArgumentsFailWithACode) {
  EXPECT_NE(Register({SyntheticData(), "--method", "no-such-method"}), 0);
  EXPECT_NE(Register({SyntheticData(), "--method", "sift", "--size", "64"}), 0);
  EXPECT_NE(Register({SyntheticData(), "--method", "sift", "--init", "random"}),
            0);
  EXPECT_NE(
      Register({SyntheticData(), "--method", "sift", "--init", "distorted:10"}),
      0);
  EXPECT_NE(Register({SyntheticData(), "--method", "sift", "--pair", "nope"}),
            0);
  EXPECT_NE(
      Register({SyntheticData(), "--method", "opencv-rgbd", "--mode", "mono"}),
      0);
  EXPECT_NE(Register({"/no/such/file.h5", "--method", "sift"}), 0);
  EXPECT_NE(Register({SyntheticData()}), 0);  // --method is required
  // sift needs no depth: mono mode runs.
  EXPECT_EQ(Register({SyntheticData(), "--method", "sift", "--mode", "mono",
                      "--json"}),
            0);
}

TEST(RegisterCommand, RealPairsImproveFromDistortedStarts) {
  REGNET_REQUIRE_SHARED(rgbd, "data/demon/rgbd_dev.h5");
  const auto names = OpenDataset(rgbd)->PairNames();
  std::string out;
  ASSERT_EQ(Register({rgbd, "--method", "opencv-rgbd", "--size", "160x120",
                      "--init", "distorted:3,0.03,5", "--pair", names[0],
                      "--pair", names[5], "--pair", names[10], "--json"},
                     &out),
            0);
  const auto doc = nlohmann::json::parse(out);
  ASSERT_EQ(doc["pairs"].size(), 3u);
  int improved = 0;
  for (const auto& p : doc["pairs"]) {
    if (p["reprojection_error_final"].is_number() &&
        p["reprojection_error_final"].get<double>() <
            p["reprojection_error_initial"].get<double>()) {
      ++improved;
    }
  }
  EXPECT_GE(improved, 2) << out;
}

TEST(RegisterCommand, CallableWithOptions) {
  RegisterCommandOptions options;
  options.data = SyntheticData();
  options.method = "sift";
  options.pairs = {OpenDataset(SyntheticData())->PairNames()[2]};
  options.json = true;
  const test::CommandOutput run = test::CaptureOutput([&]() {
    RegisterCommand(options);
    return 0;
  });
  const nlohmann::json doc = nlohmann::json::parse(run.out);
  ASSERT_EQ(doc["pairs"].size(), 1u);
  EXPECT_EQ(doc["pairs"][0]["name"], options.pairs[0]);
  EXPECT_EQ(doc["method"], "sift");
}

TEST(RegisterCommandOptions, CheckRefusesBadValues) {
  RegisterCommandOptions options;
  options.data = "data.h5";
  options.method = "sift";
  EXPECT_NO_THROW(options.Check());
  RegisterCommandOptions bad = options;
  bad.method = "";
  test::ExpectRefused(bad, "--method");
  bad = options;
  bad.init = "random";
  test::ExpectRefused(bad, "--init");
  bad = options;
  bad.size = "64";
  test::ExpectRefused(bad, "--size");
  bad = options;
  bad.mode = "stereo";
  test::ExpectRefused(bad, "--mode");
  bad = options;
  bad.method_options.iterations_per_level = -1;
  test::ExpectRefused(bad, "--iters");
  bad = options;
  bad.method_options.conventional_max_points = -5;
  test::ExpectRefused(bad, "--max-points");
  bad = options;
  bad.method_options.num_threads = 0;
  test::ExpectRefused(bad, "--threads");
  bad = options;
  bad.dataset.tum_stride = 0;
  test::ExpectRefused(bad, "--tum-stride");
}

// A known trajectory of 4 frames (world_from_cam, turning and moving) and its
// pairs k = (k, k + 1) with their true motions, listed out of order.
struct KnownSequence {
  std::vector<std::string> stamps = {"10.000", "10.033", "10.066", "10.100"};
  std::vector<Rigid3d> world_from_cam;
  std::vector<SequencePairEstimate> pairs;
};
KnownSequence Known() {
  KnownSequence s;
  for (int k = 0; k < 4; ++k) {
    s.world_from_cam.emplace_back(
        Eigen::AngleAxisd(0.2 * k, Eigen::Vector3d(0.1, 1.0, 0.2).normalized())
            .toRotationMatrix(),
        Eigen::Vector3d(1.0 + 0.1 * k, 0.5 - 0.02 * k * k, 1.6));
  }
  for (int k : {2, 0, 1}) {
    s.pairs.push_back({s.stamps[k] + "_" + s.stamps[k + 1],
                       s.world_from_cam[k + 1].Inverse() * s.world_from_cam[k],
                       s.world_from_cam[k]});
  }
  return s;
}

std::vector<Rigid3d> Poses(const std::vector<TumPose>& trajectory) {
  std::vector<Rigid3d> poses;
  for (const TumPose& p : trajectory) poses.push_back(p.world_from_cam);
  return poses;
}

TEST(ChainedTrajectory, TrueMotionsWrittenAndReadBackGiveTheGroundTruth) {
  const KnownSequence s = Known();
  const std::string path =
      test::MakeTempDir("register_trajectory") + "/trajectory.txt";
  WriteTumTrajectory(ChainedTrajectory(s.pairs), path);
  const std::vector<TumPose> back = ReadTumTrajectory(path);
  ASSERT_EQ(back.size(), 4u);
  for (size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(back[k].timestamp, s.stamps[k]);
    EXPECT_TRUE(back[k].world_from_cam.ToMatrix().isApprox(
        s.world_from_cam[k].ToMatrix(), 1e-8))
        << "frame " << k;
  }
  const RelativePoseError rpe =
      ComputeRelativePoseError(s.world_from_cam, Poses(back), 1);
  EXPECT_EQ(rpe.num_pairs, 3);
  EXPECT_NEAR(rpe.translation_rmse, 0.0, 1e-8);
  EXPECT_NEAR(rpe.rotation_rmse_deg, 0.0, 1e-6);
}

TEST(ChainedTrajectory, ErrorOfOnePairMotionIsItsRelativePoseError) {
  KnownSequence s = Known();
  // Pair (1, 2) estimated 5 cm off along x in frame 2: E_1 = gt_1 est_1^-1 has
  // translation (-0.05, 0, 0); E_0 = E_2 = I.
  s.pairs[2].cam1_from_cam0 =
      Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.05, 0, 0)) *
      s.pairs[2].cam1_from_cam0;
  const std::vector<TumPose> trajectory = ChainedTrajectory(s.pairs);
  const RelativePoseError rpe =
      ComputeRelativePoseError(s.world_from_cam, Poses(trajectory), 1);
  EXPECT_NEAR(rpe.translation_rmse, std::sqrt(0.05 * 0.05 / 3), 1e-12);
  EXPECT_NEAR(rpe.rotation_rmse_deg, 0.0, 1e-6);
  // Frames 0 and 1 are untouched; the error moves every later frame.
  EXPECT_TRUE(trajectory[1].world_from_cam.ToMatrix().isApprox(
      s.world_from_cam[1].ToMatrix(), 1e-12));
  EXPECT_GT((trajectory[3].world_from_cam.translation -
             s.world_from_cam[3].translation)
                .norm(),
            0.04);
}

TEST(ChainedTrajectory, RefusesPairsThatDoNotChain) {
  KnownSequence s = Known();
  s.pairs.erase(s.pairs.begin() + 2);  // frames 1 -> 2 missing
  try {
    ChainedTrajectory(s.pairs);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--trajectory"), std::string::npos);
  }
}

TEST(RegisterCommand, TrajectoryOfATumSequence) {
  REGNET_REQUIRE_SHARED(dir, "data/tum_fr1_xyz");
  const std::string path =
      test::MakeTempDir("register_tum") + "/trajectory.txt";
  // A budget of 0 iterations keeps the identity start: every frame stays at
  // the first frame's ground-truth pose.
  ASSERT_EQ(Register({dir, "--method", "opencv-rgbd", "--iters", "0",
                      "--trajectory", path, "--quiet"}),
            0);
  const std::vector<TumPose> trajectory = ReadTumTrajectory(path);
  const std::vector<TumPose> truth =
      ReadTumTrajectory(dir + "/groundtruth.txt");
  ASSERT_EQ(trajectory.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(trajectory[k].timestamp, truth[k].timestamp);
    EXPECT_TRUE(trajectory[k].world_from_cam.ToMatrix().isApprox(
        truth[0].world_from_cam.ToMatrix(), 1e-8));
  }
  // Two pairs leaving the first frame form no chain.
  const std::string branch = truth[0].timestamp + ":" + truth[1].timestamp +
                             "," + truth[0].timestamp + ":" +
                             truth[2].timestamp;
  EXPECT_NE(Register({dir, "--method", "opencv-rgbd", "--iters", "0",
                      "--tum-pairs", branch, "--trajectory", path, "--quiet"}),
            0);
}

}  // namespace
}  // namespace regnet
