#include "core/eval/metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/geometry/se3.h"
#include "core/util/check.h"

namespace regnet {
namespace {

Eigen::Matrix3d Rz(double deg) {
  return Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitZ())
      .toRotationMatrix();
}

TEST(RotationErrorTest, HandComputedAngles) {
  EXPECT_NEAR(RotationErrorDeg(Eigen::Matrix3d::Identity(), Rz(30)), 30.0,
              1e-9);
  EXPECT_NEAR(RotationErrorDeg(Rz(30), Eigen::Matrix3d::Identity()), 30.0,
              1e-9);
  EXPECT_NEAR(RotationErrorDeg(Rz(10), Rz(-15)), 25.0, 1e-9);
  EXPECT_NEAR(RotationErrorDeg(Eigen::Matrix3d::Identity(), Rz(180)), 180.0,
              1e-6);
  EXPECT_EQ(RotationErrorDeg(Rz(42), Rz(42)), 0.0);
  // Rounding past trace = 3 must clamp, never NaN.
  Eigen::Matrix3d almost = Eigen::Matrix3d::Identity() * (1.0 + 1e-15);
  EXPECT_TRUE(
      std::isfinite(RotationErrorDeg(Eigen::Matrix3d::Identity(), almost)));
  // The error is of R_gt^T R_pred: a common left rotation does not change it.
  const Eigen::Matrix3d rx =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_NEAR(RotationErrorDeg(rx * Rz(5), rx * Rz(25)), 20.0, 1e-9);
}

TEST(TranslationErrorTest, AnglesBetweenDirections) {
  const Eigen::Vector3d x(1, 0, 0);
  EXPECT_NEAR(TranslationErrorDeg(x, Eigen::Vector3d(0, 2, 0)), 90.0, 1e-9);
  EXPECT_NEAR(TranslationErrorDeg(x, Eigen::Vector3d(3, 3, 0)), 45.0, 1e-9);
  EXPECT_NEAR(TranslationErrorDeg(x, Eigen::Vector3d(-0.5, 0, 0)), 180.0, 1e-6);
  // Scale of either vector does not matter.
  EXPECT_NEAR(TranslationErrorDeg(5 * x, Eigen::Vector3d(1e-3, 0, 0)), 0.0,
              1e-6);
}

TEST(TranslationErrorTest, TinyPredictionIsNotNormalised) {
  const Eigen::Vector3d x(1, 0, 0);
  EXPECT_NEAR(TranslationErrorDeg(x, Eigen::Vector3d::Zero()), 90.0, 1e-12);
  // Parallel but below 1e-6: DeMoN keeps it unnormalised, so about 90 deg.
  EXPECT_NEAR(TranslationErrorDeg(x, Eigen::Vector3d(5e-7, 0, 0)), 90.0, 1e-4);
  // Just above the threshold it is normalised again.
  EXPECT_NEAR(TranslationErrorDeg(x, Eigen::Vector3d(2e-6, 0, 0)), 0.0, 1e-6);
  // A zero ground truth gives 90 deg, not NaN.
  EXPECT_NEAR(TranslationErrorDeg(Eigen::Vector3d::Zero(), x), 90.0, 1e-12);
}

TEST(MotionErrorsTest, CombinesBoth) {
  const Rigid3d gt(Rz(0), Eigen::Vector3d(1, 0, 0));
  const Rigid3d pred(Rz(12), Eigen::Vector3d(1, 1, 0));
  const MotionErrors e = ComputeMotionErrors(gt, pred);
  EXPECT_NEAR(e.rotation_deg, 12.0, 1e-9);
  EXPECT_NEAR(e.translation_deg, 45.0, 1e-9);
}

ImageF Row(std::initializer_list<float> values) {
  ImageF img(static_cast<int>(values.size()), 1, 1);
  int i = 0;
  for (float v : values) img.at(i++, 0) = v;
  return img;
}

TEST(DepthErrorsTest, HandComputedCase) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  // The last three pixels are invalid in one map or the other.
  const ImageF gt = Row({1, 2, 4, 0, nan, 3});
  const ImageF pred = Row({2, 2, 2, 1, 1, inf});
  const DepthErrors e = ComputeDepthErrors(gt, pred, 1.0, 1.0);
  EXPECT_EQ(e.num_valid, 3);
  // |1/2 - 1| + 0 + |1/2 - 1/4| = 0.75.
  EXPECT_NEAR(e.l1_inv, 0.25, 1e-12);
  // d = (ln 2, 0, -ln 2): mean 0, mean d^2 = 2 ln^2 2 / 3.
  EXPECT_NEAR(e.sc_inv, std::log(2.0) * std::sqrt(2.0 / 3.0), 1e-12);
  // 1/1 + 0 + 2/4 = 1.5.
  EXPECT_NEAR(e.l1_rel, 0.5, 1e-12);
}

TEST(DepthErrorsTest, ScalesToUnitTranslation) {
  const ImageF gt = Row({2, 4, 8});
  const ImageF pred = Row({3, 6, 12});
  // gt / 2 = (1, 2, 4) and pred / 3 = (1, 2, 4): a perfect prediction.
  const DepthErrors e = ComputeDepthErrors(gt, pred, 2.0, 3.0);
  EXPECT_NEAR(e.l1_inv, 0.0, 1e-12);
  EXPECT_NEAR(e.sc_inv, 0.0, 1e-7);
  EXPECT_NEAR(e.l1_rel, 0.0, 1e-12);
  // Without the scaling the L1 errors are not zero but sc-inv still is.
  const DepthErrors raw = ComputeDepthErrors(gt, pred, 1.0, 1.0);
  EXPECT_NEAR(raw.l1_rel, 0.5, 1e-12);
  EXPECT_NEAR(
      raw.l1_inv,
      (1.0 / 2 - 1.0 / 3 + 1.0 / 4 - 1.0 / 6 + 1.0 / 8 - 1.0 / 12) / 3.0,
      1e-12);
  EXPECT_NEAR(raw.sc_inv, 0.0, 1e-7);
}

TEST(DepthErrorsTest, NoValidPixelsAndBadInput) {
  const DepthErrors e = ComputeDepthErrors(Row({0, 0}), Row({1, 1}), 1.0, 1.0);
  EXPECT_EQ(e.num_valid, 0);
  EXPECT_TRUE(std::isnan(e.l1_inv));
  EXPECT_THROW(ComputeDepthErrors(Row({1, 1}), Row({1}), 1.0, 1.0), Error);
  EXPECT_THROW(ComputeDepthErrors(Row({1}), Row({1}), 0.0, 1.0), Error);
}

// A 100x50 fronto-parallel pair at depth 2; v1 is moved by (0.2, 0, 0) in
// camera coordinates, so every pixel moves by fx * 0.2 / 2 = 10 px.
ImagePair ShiftedPair() {
  ImagePair pair;
  pair.name = "shifted";
  for (Frame* f : {&pair.v0, &pair.v1}) {
    f->image = ImageRgb8(100, 50, 3, 128);
    f->depth = ImageF(100, 50, 1, 2.0f);
    f->camera.fx = f->camera.fy = 100.0;
    f->camera.cx = 50.0;
    f->camera.cy = 25.0;
  }
  // cam_from_world of v1: X1 = X0 + (0.2, 0, 0).
  pair.v1.cam_from_world.translation = Eigen::Vector3d(0.2, 0, 0);
  return pair;
}

TEST(ReprojectionErrorTest, HandComputedShift) {
  const ImagePair pair = ShiftedPair();
  const ReprojectionError at_gt =
      ComputeReprojectionError(pair, pair.cam1_from_cam0());
  EXPECT_EQ(at_gt.num_valid, 100 * 50);
  EXPECT_NEAR(at_gt.percent, 0.0, 1e-9);
  const ReprojectionError at_identity =
      ComputeReprojectionError(pair, Rigid3d::Identity());
  EXPECT_NEAR(at_identity.mean_pixels, 10.0, 1e-9);
  EXPECT_NEAR(at_identity.percent, 10.0, 1e-9);  // 10 px of 100
  EXPECT_NEAR(ReprojectionErrorPercent(pair, Rigid3d::Identity()), 10.0, 1e-9);
}

TEST(ReprojectionErrorTest, UsesTheMethodsDepth) {
  const ImagePair pair = ShiftedPair();
  // With D = 4 at the true pose, the predicted shift is 5 px instead of 10.
  const ImageF depth(100, 50, 1, 4.0f);
  EXPECT_NEAR(ReprojectionErrorPercent(pair, pair.cam1_from_cam0(), depth), 5.0,
              1e-9);
  // Pixels invalid in the method's depth are left out.
  ImageF half = depth;
  for (int y = 0; y < 50; ++y)
    for (int x = 0; x < 50; ++x) half.at(x, y) = 0.0f;
  const ReprojectionError e =
      ComputeReprojectionError(pair, pair.cam1_from_cam0(), half);
  EXPECT_EQ(e.num_valid, 50 * 50);
  EXPECT_NEAR(e.percent, 5.0, 1e-9);
  EXPECT_THROW(ComputeReprojectionError(pair, Rigid3d::Identity(),
                                        ImageF(10, 10, 1, 1.0f)),
               Error);
}

TEST(ReprojectionErrorTest, InvalidGroundTruthAndPointsBehind) {
  ImagePair pair = ShiftedPair();
  for (int x = 0; x < 100; ++x) pair.v0.depth.at(x, 0) = 0.0f;
  EXPECT_EQ(ComputeReprojectionError(pair, Rigid3d::Identity()).num_valid,
            100 * 49);
  // Moving v1 3 units forward puts every point (z = 2) behind it.
  const Rigid3d forward(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -3));
  const ReprojectionError e = ComputeReprojectionError(pair, forward);
  EXPECT_EQ(e.num_behind, e.num_valid);
  EXPECT_TRUE(std::isinf(e.percent));
  // No valid pixel at all: NaN, and no depth at all: an error naming the pair.
  pair.v0.depth = ImageF(100, 50, 1, 0.0f);
  EXPECT_TRUE(std::isnan(ReprojectionErrorPercent(pair, Rigid3d::Identity())));
  pair.v0.depth = ImageF();
  try {
    ReprojectionErrorPercent(pair, Rigid3d::Identity());
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("shifted"), std::string::npos);
  }
}

// A ground-truth trajectory Q (world_from_cam) and an estimate P that equals it
// except at frame 2, moved by d = (0.3, 0, 0) in the world and turned by 10
// deg about its own z.
struct PerturbedTrajectory {
  std::vector<Rigid3d> gt, estimate;
};
PerturbedTrajectory Perturbed() {
  PerturbedTrajectory t;
  t.gt = {Rigid3d(), Rigid3d(Rz(90), Eigen::Vector3d(1, 0, 0)),
          Rigid3d(Rz(90), Eigen::Vector3d(1, 1, 0))};
  t.estimate = t.gt;
  t.estimate[2] = Rigid3d(Rz(90) * Rz(10), Eigen::Vector3d(1.3, 1, 0));
  return t;
}

TEST(RelativePoseErrorTest, GroundTruthAgainstItselfIsZero) {
  const PerturbedTrajectory t = Perturbed();
  for (int delta : {1, 2}) {
    const RelativePoseError e = ComputeRelativePoseError(t.gt, t.gt, delta);
    EXPECT_EQ(e.delta, delta);
    EXPECT_EQ(e.num_pairs, 3 - delta);
    EXPECT_NEAR(e.translation_rmse, 0.0, 1e-15);
    EXPECT_NEAR(e.rotation_rmse_deg, 0.0, 1e-12);
  }
}

TEST(RelativePoseErrorTest, PerturbedTrajectoryMatchesTheHandComputation) {
  const PerturbedTrajectory t = Perturbed();
  // delta 1: E_0 = I; E_1 = (Q1^-1 Q2)^-1 (P1^-1 P2) = Q2^-1 P2 = (Rz(10),
  // R2^T d), so |trans| = 0.3 and angle = 10 deg.
  const RelativePoseError e1 = ComputeRelativePoseError(t.gt, t.estimate, 1);
  EXPECT_EQ(e1.num_pairs, 2);
  EXPECT_NEAR(e1.translation_rmse, std::sqrt((0.0 + 0.09) / 2.0), 1e-12);
  EXPECT_NEAR(e1.rotation_rmse_deg, std::sqrt((0.0 + 100.0) / 2.0), 1e-9);
  // delta 2: the one E_0 = Q2^-1 P2.
  const RelativePoseError e2 = ComputeRelativePoseError(t.gt, t.estimate, 2);
  EXPECT_EQ(e2.num_pairs, 1);
  EXPECT_NEAR(e2.translation_rmse, 0.3, 1e-12);
  EXPECT_NEAR(e2.rotation_rmse_deg, 10.0, 1e-9);
}

TEST(RelativePoseErrorTest, DoesNotDependOnTheEstimateWorldFrame) {
  const PerturbedTrajectory t = Perturbed();
  const Rigid3d other_from_world(Rz(-35), Eigen::Vector3d(4, -2, 7));
  std::vector<Rigid3d> moved;
  for (const Rigid3d& p : t.estimate) moved.push_back(other_from_world * p);
  const RelativePoseError a = ComputeRelativePoseError(t.gt, t.estimate, 1);
  const RelativePoseError b = ComputeRelativePoseError(t.gt, moved, 1);
  EXPECT_NEAR(a.translation_rmse, b.translation_rmse, 1e-12);
  EXPECT_NEAR(a.rotation_rmse_deg, b.rotation_rmse_deg, 1e-9);
}

TEST(RelativePoseErrorTest, TooFewFramesAndMismatchedTrajectories) {
  const PerturbedTrajectory t = Perturbed();
  const RelativePoseError e = ComputeRelativePoseError(t.gt, t.estimate, 3);
  EXPECT_EQ(e.num_pairs, 0);
  EXPECT_TRUE(std::isnan(e.translation_rmse));
  EXPECT_TRUE(std::isnan(e.rotation_rmse_deg));
  EXPECT_THROW(ComputeRelativePoseError(t.gt, {t.gt[0]}, 1), Error);
  EXPECT_THROW(ComputeRelativePoseError(t.gt, t.gt, 0), Error);
}

// A 64x48 pair with varied depth (some pixels invalid: 0, NaN, or behind v1
// under the ground truth), a skewed camera and a general ground-truth motion.
ImagePair VariedPair() {
  ImagePair pair;
  pair.name = "varied";
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> depth(0.3f, 4.0f);
  for (Frame* f : {&pair.v0, &pair.v1}) {
    f->image = ImageRgb8(64, 48, 3, 128);
    f->depth = ImageF(64, 48, 1, 0.0f);
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 64; ++x) f->depth.at(x, y) = depth(rng);
    f->camera.fx = 61.0;
    f->camera.fy = 58.5;
    f->camera.skew = 0.7;
    f->camera.cx = 31.3;
    f->camera.cy = 24.9;
  }
  pair.v0.depth.at(3, 4) = 0.0f;
  pair.v0.depth.at(5, 6) = std::numeric_limits<float>::quiet_NaN();
  Vector6d motion;
  motion << 0.05, -0.02, -0.5, 0.03, -0.25, 0.02;
  pair.v1.cam_from_world = SE3Exp(motion);
  return pair;
}

// The batched evaluator gives ComputeReprojectionError's values bit for bit.
TEST(ReprojectionErrorTest, EvaluatorEqualsThePerPixelLoopExactly) {
  const ImagePair pair = VariedPair();
  std::vector<Rigid3d> poses = {pair.cam1_from_cam0(), Rigid3d::Identity()};
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 0.05);
  // Several passes of poses, the last one short and not a whole number of
  // sum lanes.
  for (int k = 0; k < 150; ++k) {
    Vector6d d;
    for (int a = 0; a < 6; ++a) d[a] = n(rng);
    poses.push_back(PerturbLeft(d, pair.cam1_from_cam0()));
  }
  // Far forward: points behind v1.
  poses.push_back(
      Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -2)));
  const ReprojectionErrorEvaluator evaluator(pair);
  for (int threads : {1, 2, 3}) {
    const std::vector<ReprojectionError> batch =
        evaluator.Compute(poses, threads);
    const std::vector<double> percent = evaluator.Percent(poses, threads);
    ASSERT_EQ(batch.size(), poses.size());
    for (size_t k = 0; k < poses.size(); ++k) {
      const ReprojectionError want = ComputeReprojectionError(pair, poses[k]);
      EXPECT_EQ(batch[k].num_valid, want.num_valid) << "pose " << k;
      EXPECT_EQ(batch[k].num_behind, want.num_behind) << "pose " << k;
      EXPECT_EQ(batch[k].mean_pixels, want.mean_pixels) << "pose " << k;
      EXPECT_EQ(batch[k].percent, want.percent) << "pose " << k;
      EXPECT_EQ(percent[k], want.percent) << "pose " << k;
    }
  }
  EXPECT_LT(ComputeReprojectionError(pair, poses[0]).num_valid, 64 * 48 - 2);
  EXPECT_GT(ComputeReprojectionError(pair, poses.back()).num_behind, 0);
  EXPECT_EQ(evaluator.Compute(poses[5]).percent,
            ComputeReprojectionError(pair, poses[5]).percent);
  // With the method's depth.
  ImageF depth = pair.v0.depth;
  for (int x = 0; x < 64; ++x) depth.at(x, 7) = 0.5f * depth.at(x, 7) + 0.1f;
  depth.at(9, 9) = 0.0f;
  const ReprojectionErrorEvaluator with_depth(pair, depth);
  const std::vector<double> got = with_depth.Percent(poses, 2);
  for (size_t k = 0; k < poses.size(); ++k)
    EXPECT_EQ(got[k], ReprojectionErrorPercent(pair, poses[k], depth)) << k;
  EXPECT_THROW(ReprojectionErrorEvaluator(pair, ImageF(3, 3, 1, 1.0f)), Error);
}

}  // namespace
}  // namespace regnet
