#include "core/geometry/se3.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace regnet {

Eigen::Matrix3d Hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return m;
}

namespace {

// sin(t)/t, (1 - cos t)/t^2 and (t - sin t)/t^3, with Taylor series near 0
// where the closed forms lose precision.
void RodriguesCoefficients(double theta2, double* a, double* b, double* c) {
  if (theta2 < 1e-8) {
    *a = 1.0 - theta2 / 6.0;
    *b = 0.5 - theta2 / 24.0;
    *c = 1.0 / 6.0 - theta2 / 120.0;
    return;
  }
  const double theta = std::sqrt(theta2);
  const double s = std::sin(theta);
  const double co = std::cos(theta);
  *a = s / theta;
  *b = (1.0 - co) / theta2;
  *c = (theta - s) / (theta2 * theta);
}

}  // namespace

Eigen::Matrix3d SO3Exp(const Eigen::Vector3d& phi) {
  double a, b, c;
  RodriguesCoefficients(phi.squaredNorm(), &a, &b, &c);
  const Eigen::Matrix3d w = Hat(phi);
  return Eigen::Matrix3d::Identity() + a * w + b * w * w;
}

Eigen::Vector3d SO3Log(const Eigen::Matrix3d& rotation) {
  // Through the quaternion: atan2 is accurate near 0 and near pi alike.
  Eigen::Quaterniond q(rotation);
  q.normalize();
  Eigen::Vector3d v = q.vec();
  double w = q.w();
  if (w < 0.0) {
    v = -v;
    w = -w;
  }
  const double n = v.norm();
  if (n < 1e-12) return 2.0 * v;  // angle ~ 2 n, axis v / n
  const double angle = 2.0 * std::atan2(n, w);
  return (angle / n) * v;
}

Eigen::Matrix3d SO3LeftJacobian(const Eigen::Vector3d& phi) {
  double a, b, c;
  RodriguesCoefficients(phi.squaredNorm(), &a, &b, &c);
  const Eigen::Matrix3d w = Hat(phi);
  return Eigen::Matrix3d::Identity() + b * w + c * w * w;
}

Eigen::Matrix3d SO3LeftJacobianInverse(const Eigen::Vector3d& phi) {
  const double theta2 = phi.squaredNorm();
  const Eigen::Matrix3d w = Hat(phi);
  if (theta2 < 1e-8) {
    return Eigen::Matrix3d::Identity() - 0.5 * w + (1.0 / 12.0) * w * w;
  }
  // Singular at 2 pi only; the 3x3 inverse is exact enough everywhere else.
  return SO3LeftJacobian(phi).inverse();
}

Rigid3d SE3Exp(const Vector6d& delta) {
  const Eigen::Vector3d rho = delta.head<3>();
  const Eigen::Vector3d phi = delta.tail<3>();
  return Rigid3d(SO3Exp(phi), SO3LeftJacobian(phi) * rho);
}

Vector6d SE3Log(const Rigid3d& transform) {
  const Eigen::Vector3d phi = SO3Log(transform.rotation);
  Vector6d delta;
  delta.head<3>() = SO3LeftJacobianInverse(phi) * transform.translation;
  delta.tail<3>() = phi;
  return delta;
}

Matrix6d SE3Adjoint(const Rigid3d& transform) {
  Matrix6d ad = Matrix6d::Zero();
  const Eigen::Matrix3d& r = transform.rotation;
  ad.topLeftCorner<3, 3>() = r;
  ad.topRightCorner<3, 3>() = Hat(transform.translation) * r;
  ad.bottomRightCorner<3, 3>() = r;
  return ad;
}

Rigid3d PerturbLeft(const Vector6d& delta, const Rigid3d& transform) {
  return SE3Exp(delta) * transform;
}

Eigen::Matrix<double, 3, 6> DPerturbedPointDDelta(const Eigen::Vector3d& p) {
  Eigen::Matrix<double, 3, 6> j;
  j.leftCols<3>().setIdentity();
  j.rightCols<3>() = -Hat(p);
  return j;
}

double RotationAngle(const Eigen::Matrix3d& rotation) {
  return SO3Log(rotation).norm();
}

}  // namespace regnet
