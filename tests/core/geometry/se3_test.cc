#include "core/geometry/se3.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace regnet {
namespace {

Vector6d RandomTwist(std::mt19937* rng, double trans, double rot) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vector6d d;
  for (int i = 0; i < 3; ++i) d(i) = trans * u(*rng);
  for (int i = 3; i < 6; ++i) d(i) = rot * u(*rng);
  return d;
}

TEST(SE3, HatIsCrossProduct) {
  const Eigen::Vector3d w(0.3, -1.2, 2.0), x(-0.7, 0.4, 1.1);
  EXPECT_LT((Hat(w) * x - w.cross(x)).norm(), 1e-15);
}

TEST(SE3, SO3ExpMatchesAngleAxis) {
  std::mt19937 rng(1);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d phi = RandomTwist(&rng, 0, 3.0).tail<3>();
    const Eigen::Matrix3d ref =
        Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix();
    EXPECT_LT((SO3Exp(phi) - ref).norm(), 1e-12);
  }
  EXPECT_LT(
      (SO3Exp(Eigen::Vector3d::Zero()) - Eigen::Matrix3d::Identity()).norm(),
      1e-15);
}

TEST(SE3, ExpLogRoundTrip) {
  std::mt19937 rng(2);
  for (double scale : {1e-9, 1e-5, 0.1, 1.0, 3.0}) {
    for (int k = 0; k < 20; ++k) {
      const Vector6d d =
          RandomTwist(&rng, scale, std::min(scale, 3.0 / std::sqrt(3.0)));
      const Vector6d back = SE3Log(SE3Exp(d));
      EXPECT_LT((back - d).norm(), 1e-9 * std::max(1.0, d.norm()))
          << "scale " << scale;
    }
  }
  // Near pi the rotation survives the round trip (the axis sign may flip).
  const Eigen::Vector3d phi = Eigen::Vector3d(0.0, 0.0, M_PI - 1e-7);
  EXPECT_LT((SO3Exp(SO3Log(SO3Exp(phi))) - SO3Exp(phi)).norm(), 1e-9);
  EXPECT_NEAR(RotationAngle(SO3Exp(phi)), M_PI - 1e-7, 1e-9);
}

TEST(SE3, PureTranslationAndRotation) {
  Vector6d d = Vector6d::Zero();
  d.head<3>() = Eigen::Vector3d(1, 2, 3);
  const Rigid3d t = SE3Exp(d);
  EXPECT_LT((t.rotation - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_LT((t.translation - Eigen::Vector3d(1, 2, 3)).norm(), 1e-15);
  d.setZero();
  d(5) = 0.5;
  EXPECT_NEAR(RotationAngle(SE3Exp(d).rotation), 0.5, 1e-14);
}

TEST(SE3, LeftJacobianInverse) {
  std::mt19937 rng(3);
  for (double s : {1e-6, 0.5, 2.0}) {
    const Eigen::Vector3d phi = RandomTwist(&rng, 0, s).tail<3>();
    EXPECT_LT((SO3LeftJacobian(phi) * SO3LeftJacobianInverse(phi) -
               Eigen::Matrix3d::Identity())
                  .norm(),
              1e-10);
  }
}

TEST(SE3, AdjointConjugates) {
  std::mt19937 rng(4);
  for (int k = 0; k < 20; ++k) {
    const Rigid3d t = SE3Exp(RandomTwist(&rng, 2.0, 1.5));
    const Vector6d d = RandomTwist(&rng, 0.5, 0.5);
    const Rigid3d lhs = t * SE3Exp(d) * t.Inverse();
    const Rigid3d rhs = SE3Exp(SE3Adjoint(t) * d);
    EXPECT_LT((lhs.ToMatrix() - rhs.ToMatrix()).norm(), 1e-10);
  }
}

TEST(SE3, ComposeInverse) {
  std::mt19937 rng(5);
  const Rigid3d a = SE3Exp(RandomTwist(&rng, 1.0, 1.0));
  const Rigid3d b = SE3Exp(RandomTwist(&rng, 1.0, 1.0));
  const Eigen::Vector3d x(0.2, -0.3, 1.5);
  EXPECT_LT(((a * b) * x - a * (b * x)).norm(), 1e-12);
  EXPECT_LT(((a * a.Inverse()).ToMatrix() - Eigen::Matrix4d::Identity()).norm(),
            1e-12);
  EXPECT_LT((PerturbLeft(SE3Log(b), a).ToMatrix() - (b * a).ToMatrix()).norm(),
            1e-10);
}

TEST(SE3, PerturbedPointJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(6);
  const Rigid3d t = SE3Exp(RandomTwist(&rng, 1.0, 1.0));
  const Eigen::Vector3d x(0.4, -0.8, 2.5);
  const Eigen::Matrix<double, 3, 6> j = DPerturbedPointDDelta(t * x);
  const double eps = 1e-6;
  for (int i = 0; i < 6; ++i) {
    Vector6d e = Vector6d::Zero();
    e(i) = eps;
    const Eigen::Vector3d fd =
        (PerturbLeft(e, t) * x - PerturbLeft(-e, t) * x) / (2 * eps);
    EXPECT_LT((fd - j.col(i)).norm(), 1e-8) << "column " << i;
  }
}

}  // namespace
}  // namespace regnet
