#include "core/eval/eval_trial.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "core/geometry/se3.h"
#include "tests/core/eval/eval_test_util.h"

namespace regnet {
namespace {

using test::FakeFactory;
using test::FakeOptions;
using test::Instances;
using test::MakePair;
using test::Raw;

// The starts sample PROTOCOL.md's ranges: each rotation-vector component in
// [-a, a], translation norm in [0, b mean(D0)], both ranges used.
TEST(TrialStart, SamplesThePresetRanges) {
  const ImagePair pair = MakePair("scene/0", 0.2, 3.0f);
  const Rigid3d gt = pair.cam1_from_cam0();
  for (DistortionPreset preset :
       {DistortionPreset::kPaper, DistortionPreset::kWide}) {
    EvaluationOptions o = FakeOptions({"keep"}, 0);
    o.preset = preset;
    const double a = o.Distortion().max_rotation_deg * M_PI / 180.0;
    const double b = o.Distortion().max_translation_ratio * 3.0;
    double max_component = 0.0, max_norm = 0.0;
    double min_norm = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 2000; ++k) {
      const Rigid3d delta = TrialStart(pair, o, k) * gt.Inverse();
      const Eigen::Vector3d phi = SO3Log(delta.rotation);
      for (int i = 0; i < 3; ++i) {
        EXPECT_LE(std::abs(phi[i]), a + 1e-9);
        max_component = std::max(max_component, std::abs(phi[i]));
      }
      const double n = delta.translation.norm();
      EXPECT_LE(n, b + 1e-12);
      max_norm = std::max(max_norm, n);
      min_norm = std::min(min_norm, n);
    }
    EXPECT_GT(max_component, 0.98 * a);
    EXPECT_GT(max_norm, 0.98 * b);
    EXPECT_LT(min_norm, 0.02 * b);
  }
}

// Starts depend on (seed, pair name, trial) only.
TEST(TrialStart, DependsOnSeedNameAndTrialOnly) {
  const ImagePair a = MakePair("p", 0.2);
  ImagePair a_copy = MakePair("p", 0.2);
  a_copy.v0.image = ImageRgb8(40, 30, 3, 7);  // other content, same name
  const ImagePair b = MakePair("q", 0.2);
  EvaluationOptions o = FakeOptions({"keep"}, 0);
  const Rigid3d s = TrialStart(a, o, 3);
  EXPECT_TRUE(s.ToMatrix().isApprox(TrialStart(a_copy, o, 3).ToMatrix(), 0.0));
  EXPECT_FALSE(s.ToMatrix().isApprox(TrialStart(a, o, 4).ToMatrix(), 1e-9));
  EXPECT_FALSE(s.ToMatrix().isApprox(TrialStart(b, o, 3).ToMatrix(), 1e-9));
  o.seed = 8;
  EXPECT_FALSE(s.ToMatrix().isApprox(TrialStart(a, o, 3).ToMatrix(), 1e-9));
}

TEST(EvaluatePair, EveryMethodRunsOnTheSameTrials) {
  const ImagePair pair = MakePair("p", 0.2);
  EvaluationOptions o = FakeOptions({"keep", "oracle"}, 5);
  const auto methods = Instances(o);
  const auto records = EvaluatePair(pair, "file", o, Raw(methods));
  ASSERT_EQ(records.size(), 12u);  // 2 methods x (identity + 5)
  for (int m = 0; m < 2; ++m) {
    EXPECT_EQ(records[m * 6].trial, kIdentityTrial);
    for (int k = 0; k < 5; ++k) {
      const TrialRecord& r = records[m * 6 + 1 + k];
      EXPECT_EQ(r.method, o.methods[m]);
      EXPECT_EQ(r.trial, k);
      EXPECT_EQ(r.file, "file");
      EXPECT_EQ(r.pair, "p");
      // Same start for both methods: same initial error.
      EXPECT_EQ(r.initial_error_pct, records[1 + k].initial_error_pct);
    }
  }
  // keep returns the start: its final pose is exactly TrialStart.
  for (int k = 0; k < 5; ++k) {
    EXPECT_TRUE(records[1 + k].cam1_from_cam0.ToMatrix().isApprox(
        TrialStart(pair, o, k).ToMatrix(), 0.0));
    EXPECT_EQ(records[1 + k].final_error_pct, records[1 + k].initial_error_pct);
    EXPECT_NEAR(records[7 + k].final_error_pct, 0.0, 1e-9);
  }
  EXPECT_NEAR(records[6].rotation_error_deg, 0.0, 1e-9);
  EXPECT_NEAR(records[6].translation_error_deg, 0.0, 1e-6);
}

// Hand-computed: on the z = 2 plane with f = 40, width 40, a translation error
// of dx moves every point by 20 dx px = 50 dx % of the width.
TEST(EvaluatePair, ReprojectionErrorOfAHandComputedCase) {
  const ImagePair pair = MakePair("p", 0.1);
  EvaluationOptions o = FakeOptions({"keep", "offset"}, 0);
  const auto methods = Instances(o);
  const auto records = EvaluatePair(pair, "f", o, Raw(methods));
  ASSERT_EQ(records.size(), 2u);
  // Identity start against t = (0.1, 0.01, 0): |(2, 0.2)| px of 40.
  const double identity_pct = std::hypot(2.0, 0.2) / 40.0 * 100.0;
  EXPECT_NEAR(records[0].initial_error_pct, identity_pct, 1e-9);
  EXPECT_NEAR(records[0].final_error_pct, identity_pct, 1e-9);
  EXPECT_NEAR(records[1].final_error_pct, 2.5, 1e-9);
  // The pose is exact in rotation; its translation direction is off.
  EXPECT_NEAR(records[1].rotation_error_deg, 0.0, 1e-9);
  const double expected_t =
      std::acos(Eigen::Vector3d(0.1, 0.01, 0)
                    .normalized()
                    .dot(Eigen::Vector3d(0.15, 0.01, 0).normalized())) *
      180.0 / M_PI;
  EXPECT_NEAR(records[1].translation_error_deg, expected_t, 1e-9);
  EXPECT_EQ(records[1].termination, "max_iterations");
}

// Mono: the methods see no depth; the final error uses the depth they return
// and the DeMoN depth errors are recorded for the identity start.
TEST(EvaluatePair, MonoModeUsesTheMethodsDepth) {
  const ImagePair pair = MakePair("p", 0.1);
  std::atomic<int> calls{0}, with_depth{0};
  EvaluationOptions o = FakeOptions({"depth2"}, 2);
  o.mode = DepthMode::kMono;
  o.method_factory = FakeFactory(&calls, &with_depth);
  const auto methods = Instances(o);
  const auto records = EvaluatePair(pair, "f", o, Raw(methods));
  EXPECT_EQ(calls.load(), 3);
  EXPECT_EQ(with_depth.load(), 0);
  // With depth 4 instead of 2, the ground-truth translation shifts points by
  // f t / 4 instead of f t / 2: errors |(1, 0.1)| px.
  EXPECT_NEAR(records[0].final_error_pct, std::hypot(1.0, 0.1) / 40.0 * 100.0,
              1e-9);
  EXPECT_NEAR(records[0].depth_l1_inv, 0.25 * std::hypot(0.1, 0.01), 1e-6);
  EXPECT_NEAR(records[0].depth_sc_inv, 0.0, 1e-6);
  EXPECT_NEAR(records[0].depth_l1_rel, 1.0, 1e-6);
  EXPECT_TRUE(std::isnan(records[1].depth_l1_inv));  // distorted trial
  // The initial depth, 1 or 4 against 2 at the final pose's scale |t|:
  // |1/z - 1/2| |t| is 0.5 |t| or 0.25 |t|, log(z / 2) is -log 2 or log 2
  // (mean 0, so sc-inv = log 2), |z - 2| / 2 is 0.5 or 1.
  const double t = std::hypot(0.1, 0.01);
  EXPECT_NEAR(records[0].initial_depth_l1_inv, 0.375 * t, 1e-6);
  EXPECT_NEAR(records[0].initial_depth_sc_inv, std::log(2.0), 1e-6);
  EXPECT_NEAR(records[0].initial_depth_l1_rel, 0.75, 1e-6);
  EXPECT_TRUE(std::isnan(records[1].initial_depth_l1_inv));

  // RGB-D: the method gets D0 and the error uses D0.
  o.mode = DepthMode::kRgbd;
  calls = 0;
  const auto rgbd = EvaluatePair(pair, "f", o, Raw(methods));
  EXPECT_EQ(with_depth.load(), 3);
  EXPECT_NEAR(rgbd[0].final_error_pct, 0.0, 1e-9);
  EXPECT_TRUE(std::isnan(rgbd[0].depth_l1_inv));
  EXPECT_TRUE(std::isnan(rgbd[0].initial_depth_l1_inv));
}

TEST(EvaluatePair, AThrowingMethodIsRecordedAsAFailure) {
  const ImagePair pair = MakePair("p", 0.1);
  EvaluationOptions o = FakeOptions({"throw"}, 1);
  const auto methods = Instances(o);
  const auto records = EvaluatePair(pair, "f", o, Raw(methods));
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[1].termination, "exception");
  EXPECT_EQ(records[1].final_error_pct, records[1].initial_error_pct);
}

}  // namespace
}  // namespace regnet
