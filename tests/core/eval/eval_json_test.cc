#include "core/eval/eval_json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "core/util/check.h"
#include "core/util/file_util.h"
#include "tests/core/eval/eval_test_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(EvaluationFileName, KeepsNamesApartAndSafe) {
  EXPECT_EQ(EvaluationFileName("0001"), "0001");
  EXPECT_EQ(EvaluationFileName("group/0"), "group%2F0");
  EXPECT_EQ(EvaluationFileName("a b"), "a%20b");
  EXPECT_NE(EvaluationFileName("a/b"), EvaluationFileName("a%2Fb"));
  EXPECT_EQ(EvaluationFileName(".."), "%2E.");
  EXPECT_EQ(PairFilePath("/d", "alpha", "a/0"), "/d/pairs/alpha/a%2F0.json");
}

TrialRecord SomeTrial() {
  TrialRecord r;
  r.method = "m";
  r.file = "f";
  r.pair = "p/1";
  r.trial = 4;
  r.initial_error_pct = 12.5;
  r.final_error_pct = kInf;
  r.rotation_error_deg = 0.75;
  r.translation_error_deg = kNaN;
  r.time_ms = 3.25;
  r.termination = "max_iterations";
  r.depth_l1_inv = 0.5;
  r.cam1_from_cam0 =
      Rigid3d(Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 2, 3).normalized())
                  .toRotationMatrix(),
              Eigen::Vector3d(0.1, -0.2, 0.3));
  return r;
}

// Non-finite values are stored as null and read back as +inf (errors) or
// NaN (optional values); everything else round-trips exactly.
TEST(TrialJson, RoundTripsWithNonFiniteValues) {
  const TrialRecord r = SomeTrial();
  const nlohmann::json j = TrialToJson(r);
  EXPECT_TRUE(j["final_error_pct"].is_null());
  EXPECT_TRUE(j["translation_error_deg"].is_null());
  EXPECT_TRUE(j["depth_errors"]["sc_inv"].is_null());
  const TrialRecord back = TrialFromJson(nlohmann::json::parse(j.dump()));
  EXPECT_EQ(back.method, r.method);
  EXPECT_EQ(back.pair, r.pair);
  EXPECT_EQ(back.trial, 4);
  EXPECT_EQ(back.initial_error_pct, 12.5);
  EXPECT_EQ(back.final_error_pct, kInf);
  EXPECT_EQ(back.rotation_error_deg, 0.75);
  EXPECT_TRUE(std::isnan(back.translation_error_deg));
  EXPECT_EQ(back.depth_l1_inv, 0.5);
  EXPECT_TRUE(std::isnan(back.depth_sc_inv));
  EXPECT_TRUE(back.cam1_from_cam0.ToMatrix().isApprox(
      r.cam1_from_cam0.ToMatrix(), 0.0));

  TrialRecord identity = r;
  identity.trial = kIdentityTrial;
  identity.depth_l1_inv = kNaN;
  const nlohmann::json ij = TrialToJson(identity);
  EXPECT_EQ(ij["trial"], "identity");
  EXPECT_FALSE(ij.contains("depth_errors"));
  EXPECT_EQ(TrialFromJson(ij).trial, kIdentityTrial);
  nlohmann::json bad = ij;
  bad["trial"] = "first";
  EXPECT_THROW(TrialFromJson(bad), Error);
}

TEST(TrialJson, KeptStageOfAComposedMethodRoundTrips) {
  TrialRecord r = SomeTrial();
  EXPECT_FALSE(TrialToJson(r).contains("kept_stage"));
  r.method = "sift-pnp+regnet";
  r.kept_stage = "sift-pnp";
  const nlohmann::json j = TrialToJson(r);
  EXPECT_EQ(j["kept_stage"], "sift-pnp");
  EXPECT_EQ(TrialFromJson(j).kept_stage, "sift-pnp");
}

TEST(ConfigJson, DifferenceNamesTheFirstDifferingField) {
  EvaluationOptions o = test::FakeOptions({"keep"}, 3);
  const nlohmann::json a = ConfigJson(o, "");
  EXPECT_EQ(ConfigDifference(a, a), "");
  EXPECT_FALSE(a.contains("conventional_max_points"));
  o.seed = 8;
  EXPECT_EQ(ConfigDifference(a, ConfigJson(o, "")), "seed 7 vs 8");
  nlohmann::json b = a;
  b.erase("mode");
  EXPECT_EQ(ConfigDifference(a, b), "mode missing");
  EXPECT_EQ(ConfigDifference(b, a), "mode missing");
  o.methods = {"keep", "conventional"};
  EXPECT_TRUE(ConfigJson(o, "").contains("conventional_max_points"));
}

TEST(PairFile, RoundTripsAndRejectsMalformedFiles) {
  const std::string dir = test::MakeTempDir("eval_pair_file");
  PairFile f;
  f.config = ConfigJson(test::FakeOptions({"keep"}, 1), "");
  f.file.label = "alpha";
  f.file.path = "/memory/alpha.h5";
  f.file.hash = "fnv1a64:alpha";
  f.pair = "a/0";
  f.records = {SomeTrial(), SomeTrial()};
  const std::string path = dir + "/pair.json";
  WritePairFile(f, path);
  const PairFile back = ReadPairFile(path);
  EXPECT_EQ(back.config, f.config);
  EXPECT_EQ(back.file.label, "alpha");
  EXPECT_EQ(back.file.hash, "fnv1a64:alpha");
  EXPECT_EQ(back.pair, "a/0");
  ASSERT_EQ(back.records.size(), 2u);
  EXPECT_EQ(back.records[1].initial_error_pct, 12.5);

  WriteFileAtomic(dir + "/not_json.json", "{");
  EXPECT_THROW(ReadPairFile(dir + "/not_json.json"), Error);
  WriteFileAtomic(dir + "/no_trials.json", "{\"config\": {}}");
  EXPECT_THROW(ReadPairFile(dir + "/no_trials.json"), Error);
}

// Pair files are listed sorted; hidden files and directories are skipped.
TEST(PairFile, ListingSkipsHiddenFiles) {
  const std::string dir = test::MakeTempDir("eval_list");
  for (const char* rel : {"pairs/b/2.json", "pairs/a/1.json", "pairs/a/.t.json",
                          "pairs/.hidden/3.json", "pairs/a/4.txt"}) {
    const std::string path = dir + "/" + rel;
    std::filesystem::create_directories(
        std::filesystem::path(path).parent_path());
    WriteFileAtomic(path, "{}");
  }
  EXPECT_EQ(ListPairFiles(dir),
            (std::vector<std::string>{dir + "/pairs/a/1.json",
                                      dir + "/pairs/b/2.json"}));
  EXPECT_TRUE(ListPairFiles(dir + "/none").empty());
}

}  // namespace
}  // namespace regnet
