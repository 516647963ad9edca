#include "core/eval/eval_json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/util/check.h"
#include "tests/core/eval/eval_test_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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
  r.initial_depth_l1_inv = 0.75;
  r.initial_depth_l1_rel = 0.25;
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
  EXPECT_TRUE(j["initial_depth_errors"]["sc_inv"].is_null());
  EXPECT_EQ(back.initial_depth_l1_inv, 0.75);
  EXPECT_TRUE(std::isnan(back.initial_depth_sc_inv));
  EXPECT_EQ(back.initial_depth_l1_rel, 0.25);
  EXPECT_TRUE(back.cam1_from_cam0.ToMatrix().isApprox(
      r.cam1_from_cam0.ToMatrix(), 0.0));

  TrialRecord identity = r;
  identity.trial = kIdentityTrial;
  identity.depth_l1_inv = kNaN;
  identity.initial_depth_l1_inv = identity.initial_depth_l1_rel = kNaN;
  const nlohmann::json ij = TrialToJson(identity);
  EXPECT_EQ(ij["trial"], "identity");
  EXPECT_FALSE(ij.contains("depth_errors"));
  EXPECT_FALSE(ij.contains("initial_depth_errors"));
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

// Values of the wrong type are refused, not converted.
TEST(TrialJson, RefusesValuesOfTheWrongType) {
  const nlohmann::json good = TrialToJson(SomeTrial());
  for (const char* key : {"method", "trial", "termination", "R", "t"}) {
    nlohmann::json bad = good;
    bad.erase(key);
    EXPECT_THROW(TrialFromJson(bad), Error) << key;
  }
  nlohmann::json bad = good;
  bad["initial_error_pct"] = true;
  EXPECT_THROW(TrialFromJson(bad), Error);
  bad = good;
  bad["trial"] = 2.0;
  EXPECT_THROW(TrialFromJson(bad), Error);
  bad = good;
  bad["trial"] = 4294967296ll;
  EXPECT_THROW(TrialFromJson(bad), Error);
  bad = good;
  bad["R"][1] = {1, 2};
  EXPECT_THROW(TrialFromJson(bad), Error);
  bad = good;
  bad["t"][2] = nullptr;
  EXPECT_THROW(TrialFromJson(bad), Error);
  bad = good;
  bad["depth_errors"] = "none";
  EXPECT_THROW(TrialFromJson(bad), Error);
  EXPECT_THROW(TrialFromJson(nlohmann::json::array()), Error);
}

}  // namespace
}  // namespace regnet
