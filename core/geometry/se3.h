#pragma once

#include <Eigen/Core>

#include "core/geometry/rigid3.h"

namespace regnet {

// SE(3) on the host (Eigen). Tangent vectors are delta = (rho, phi):
// translation part first, rotation (axis-angle) second. Poses are perturbed on
// the left,
//
//   T <- SE3Exp(delta) * T,
//
// which is the update of the LM solver (core/lm_solver.h) and the
// parametrisation every Jacobian of the engine (numerical or learned) is
// expressed in.

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// [w]x, the skew-symmetric matrix with Hat(w) * x = w.cross(x).
Eigen::Matrix3d Hat(const Eigen::Vector3d& w);

// Rodrigues: exp([phi]x). Stable near phi = 0 (Taylor series).
Eigen::Matrix3d SO3Exp(const Eigen::Vector3d& phi);
// Inverse of SO3Exp, angle in [0, pi]. Stable near the identity and near pi.
Eigen::Vector3d SO3Log(const Eigen::Matrix3d& rotation);
// The left Jacobian of SO(3), V(phi) = I + (1 - cos t)/t^2 [phi]x +
// (t - sin t)/t^3 [phi]x^2, t = |phi|; SE3Exp's translation is V(phi) * rho.
Eigen::Matrix3d SO3LeftJacobian(const Eigen::Vector3d& phi);
Eigen::Matrix3d SO3LeftJacobianInverse(const Eigen::Vector3d& phi);

// exp of the twist delta = (rho, phi): rotation SO3Exp(phi), translation
// SO3LeftJacobian(phi) * rho.
Rigid3d SE3Exp(const Vector6d& delta);
// Inverse of SE3Exp: SE3Exp(SE3Log(T)) == T.
Vector6d SE3Log(const Rigid3d& transform);

// The adjoint in the (rho, phi) ordering, so that
//   T * SE3Exp(delta) * T^-1 == SE3Exp(SE3Adjoint(T) * delta),
//   SE3Adjoint(T) = [R, [t]x R; 0, R].
Matrix6d SE3Adjoint(const Rigid3d& transform);

// The left-perturbed pose SE3Exp(delta) * transform.
Rigid3d PerturbLeft(const Vector6d& delta, const Rigid3d& transform);

// d(SE3Exp(delta) * p)/d delta at delta = 0 for the already transformed point
// p = T * X: [I | -[p]x] (3x6). This is the pose part of every warp Jacobian.
Eigen::Matrix<double, 3, 6> DPerturbedPointDDelta(const Eigen::Vector3d& p);

// Rotation angle of a rotation matrix in radians, in [0, pi].
double RotationAngle(const Eigen::Matrix3d& rotation);

}  // namespace regnet
