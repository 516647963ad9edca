#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace regnet {

// A rigid transform b_from_a, mapping points from frame a into frame b:
//
//   x_in_b = b_from_a * x_in_a = rotation * x_in_a + translation.
//
// This is the one place the convention is written. Names always say both
// frames: cam1_from_cam0 maps points of view 0's camera frame into view 1's;
// DeMoN stores cam_from_world (X_cam = R * X_world + t). Composition reads
// right to left: c_from_a = c_from_b * b_from_a.
struct Rigid3d {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3d() = default;
  Rigid3d(const Eigen::Matrix3d& r, const Eigen::Vector3d& t)
      : rotation(r), translation(t) {}

  static Rigid3d Identity() { return Rigid3d(); }
  // From a 3x4 [R | t] or 4x4 homogeneous matrix.
  static Rigid3d FromMatrix(const Eigen::Matrix4d& m) {
    return Rigid3d(m.topLeftCorner<3, 3>(), m.topRightCorner<3, 1>());
  }

  Eigen::Matrix4d ToMatrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = rotation;
    m.topRightCorner<3, 1>() = translation;
    return m;
  }

  Rigid3d Inverse() const {
    const Eigen::Matrix3d rt = rotation.transpose();
    return Rigid3d(rt, -rt * translation);
  }

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const {
    return rotation * x + translation;
  }
  Rigid3d operator*(const Rigid3d& other) const {
    return Rigid3d(rotation * other.rotation,
                   rotation * other.translation + translation);
  }
};

}  // namespace regnet
