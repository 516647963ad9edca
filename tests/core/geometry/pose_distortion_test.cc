#include "core/geometry/pose_distortion.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>

#include "core/util/check.h"

namespace regnet {
namespace {

Rigid3d SomeGroundTruth() {
  return Rigid3d(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())
                     .toRotationMatrix(),
                 Eigen::Vector3d(0.4, -0.1, 0.2));
}

// Each preset has one name, and its bounds are the ones of
// docs/PROTOCOL.md section 3.
TEST(PoseDistortionTest, PresetNamesAndBounds) {
  for (DistortionPreset preset :
       {DistortionPreset::kPaper, DistortionPreset::kWide}) {
    EXPECT_EQ(ParseDistortionPreset(DistortionPresetName(preset)), preset);
    const DistortionOptions o = DistortionOptions::Preset(preset, 9);
    EXPECT_EQ(o.seed, 9u);
    const DistortionOptions parsed =
        DistortionOptions::Parse(std::string(DistortionPresetName(preset)));
    EXPECT_EQ(parsed.max_rotation_deg, o.max_rotation_deg);
    EXPECT_EQ(parsed.max_translation_ratio, o.max_translation_ratio);
  }
  const DistortionOptions paper = DistortionOptions::Paper(1);
  EXPECT_EQ(paper.max_rotation_deg, 10.0);
  EXPECT_EQ(paper.max_translation_ratio, 0.1);
  EXPECT_EQ(paper.seed, 1u);
  const DistortionOptions wide = DistortionOptions::Wide(2);
  EXPECT_EQ(wide.max_rotation_deg, 20.0);
  EXPECT_EQ(wide.max_translation_ratio, 0.25);
  EXPECT_EQ(wide.seed, 2u);
  EXPECT_EQ(ParseDistortionPreset("wide"), DistortionPreset::kWide);
  EXPECT_THROW(ParseDistortionPreset("huge"), Error);
}

TEST(PoseDistortionTest, PresetsAndParsing) {
  const DistortionOptions paper = DistortionOptions::Parse("paper");
  EXPECT_EQ(paper.max_rotation_deg, 10.0);
  EXPECT_EQ(paper.max_translation_ratio, 0.1);
  EXPECT_EQ(paper.seed, 0u);
  const DistortionOptions wide = DistortionOptions::Parse("wide,17");
  EXPECT_EQ(wide.max_rotation_deg, 20.0);
  EXPECT_EQ(wide.max_translation_ratio, 0.25);
  EXPECT_EQ(wide.seed, 17u);
  const DistortionOptions custom = DistortionOptions::Parse("15,0.2,3");
  EXPECT_EQ(custom.max_rotation_deg, 15.0);
  EXPECT_EQ(custom.max_translation_ratio, 0.2);
  EXPECT_EQ(custom.seed, 3u);
  EXPECT_EQ(DistortionOptions::Parse("5,0").seed, 0u);
  EXPECT_EQ(custom.ToString(), "a=15deg b=0.2 seed=3");
  for (const char* bad : {"", "10", "x,0.1", "10,0.1,-1", "10,0.1,2,3",
                          "200,0.1", "10,-0.1", "paper,1,2", "10,0.1x"}) {
    EXPECT_THROW(DistortionOptions::Parse(bad), Error) << bad;
  }
  DistortionOptions o;
  o.max_translation_ratio = std::numeric_limits<double>::infinity();
  EXPECT_THROW(o.Check(), Error);
}

TEST(PoseDistortionTest, DeterministicPerPairAndTrial) {
  const Rigid3d gt = SomeGroundTruth();
  const DistortionOptions o = DistortionOptions::Paper(7);
  const Rigid3d a = DistortedPose(gt, 2.0, o, "pair/0", 3);
  const Rigid3d b = DistortedPose(gt, 2.0, o, "pair/0", 3);
  EXPECT_EQ(a.ToMatrix(), b.ToMatrix());
  EXPECT_NE(a.ToMatrix(), DistortedPose(gt, 2.0, o, "pair/0", 4).ToMatrix());
  EXPECT_NE(a.ToMatrix(), DistortedPose(gt, 2.0, o, "pair/1", 3).ToMatrix());
  EXPECT_NE(a.ToMatrix(),
            DistortedPose(gt, 2.0, DistortionOptions::Paper(8), "pair/0", 3)
                .ToMatrix());
  EXPECT_NE(TrialSeed(0, "a", 0), TrialSeed(0, "b", 0));
  EXPECT_NE(TrialSeed(0, "a", 0), TrialSeed(0, "a", 1));
  EXPECT_NE(TrialSeed(0, "a", 0), TrialSeed(1, "a", 0));
  // Fixed value: the derivation is part of the protocol (results must be
  // reproducible across builds and platforms).
  EXPECT_EQ(TrialSeed(42, "0000", 3), 10482202152572454868ULL);
  std::mt19937_64 rng(TrialSeed(42, "0000", 3));
  EXPECT_DOUBLE_EQ(UniformUnit(rng), 0.93791797450463421);
}

TEST(PoseDistortionTest, ZeroBoundsGiveGroundTruth) {
  const Rigid3d gt = SomeGroundTruth();
  DistortionOptions o;
  o.max_rotation_deg = 0.0;
  o.max_translation_ratio = 0.0;
  const Rigid3d t = DistortedPose(gt, 3.0, o, "p", 0);
  EXPECT_TRUE(t.ToMatrix().isApprox(gt.ToMatrix(), 1e-12));
}

// Samples many trials and checks every component range and the spread.
void CheckRanges(const DistortionOptions& o, double mean_depth) {
  const Rigid3d gt = SomeGroundTruth();
  const double a = o.max_rotation_deg * M_PI / 180.0;
  const double t_max = o.max_translation_ratio * mean_depth;
  const int n = 4000;
  Eigen::Vector3d phi_min = Eigen::Vector3d::Constant(1e9);
  Eigen::Vector3d phi_max = Eigen::Vector3d::Constant(-1e9);
  Eigen::Vector3d phi_mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir_mean = Eigen::Vector3d::Zero();
  double norm_min = 1e9, norm_max = 0.0, norm_mean = 0.0;
  for (int k = 0; k < n; ++k) {
    const Rigid3d t = DistortedPose(gt, mean_depth, o, "range", k);
    // Delta = T_init * T_gt^-1.
    const Rigid3d delta = t * gt.Inverse();
    const Eigen::AngleAxisd aa(delta.rotation);
    const Eigen::Vector3d phi = aa.angle() * aa.axis();
    phi_min = phi_min.cwiseMin(phi);
    phi_max = phi_max.cwiseMax(phi);
    phi_mean += phi / n;
    const double norm = delta.translation.norm();
    norm_min = std::min(norm_min, norm);
    norm_max = std::max(norm_max, norm);
    norm_mean += norm / n;
    if (norm > 1e-12) dir_mean += delta.translation / norm / n;
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(phi_min[i], -a - 1e-9);
    EXPECT_LE(phi_max[i], a + 1e-9);
    // Uniform in [-a, a]: the extremes are reached and the mean is about 0.
    EXPECT_LT(phi_min[i], -0.98 * a);
    EXPECT_GT(phi_max[i], 0.98 * a);
    EXPECT_NEAR(phi_mean[i], 0.0, 0.05 * a);
    EXPECT_NEAR(dir_mean[i], 0.0, 0.05);
  }
  EXPECT_GE(norm_min, 0.0);
  EXPECT_LE(norm_max, t_max + 1e-12);
  EXPECT_LT(norm_min, 0.01 * t_max);
  EXPECT_GT(norm_max, 0.99 * t_max);
  // Norm uniform in [0, t_max]: mean t_max / 2.
  EXPECT_NEAR(norm_mean, 0.5 * t_max, 0.03 * t_max);
}

TEST(PoseDistortionTest, PaperRanges) {
  CheckRanges(DistortionOptions::Paper(1), 2.5);
}

TEST(PoseDistortionTest, WideRanges) {
  CheckRanges(DistortionOptions::Wide(2), 0.8);
}

TEST(PoseDistortionTest, MeanValidDepthSkipsInvalid) {
  ImageF d(4, 1, 1);
  d.at(0, 0) = 1.0f;
  d.at(1, 0) = 0.0f;
  d.at(2, 0) = std::numeric_limits<float>::quiet_NaN();
  d.at(3, 0) = 3.0f;
  EXPECT_DOUBLE_EQ(MeanValidDepth(d), 2.0);
  EXPECT_EQ(MeanValidDepth(ImageF(3, 3, 1, 0.0f)), 0.0);
  EXPECT_THROW(DistortedPose(Rigid3d(), -1.0, DistortionOptions(), "p", 0),
               Error);
}

}  // namespace
}  // namespace regnet
