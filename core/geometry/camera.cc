#include "core/geometry/camera.h"

#include <Eigen/LU>

namespace regnet {

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx, skew, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

Eigen::Matrix3d PinholeCamera::KInverse() const { return K().inverse(); }

Eigen::Vector2d PinholeCamera::Project(const Eigen::Vector3d& p) const {
  const double inv_z = 1.0 / p.z();
  return {fx * p.x() * inv_z + skew * p.y() * inv_z + cx,
          fy * p.y() * inv_z + cy};
}

Eigen::Vector3d PinholeCamera::Unproject(const Eigen::Vector2d& uv,
                                         double depth) const {
  const double y = (uv.y() - cy) / fy;
  const double x = (uv.x() - cx - skew * y) / fx;
  return {x * depth, y * depth, depth};
}

PinholeCamera PinholeCamera::Scaled(double sx, double sy) const {
  PinholeCamera c;
  c.fx = fx * sx;
  c.fy = fy * sy;
  c.skew = skew * sx;
  c.cx = cx * sx;
  c.cy = cy * sy;
  return c;
}

bool PinholeCamera::operator==(const PinholeCamera& o) const {
  return fx == o.fx && fy == o.fy && cx == o.cx && cy == o.cy && skew == o.skew;
}

}  // namespace regnet
