#include "core/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/geometry/se3.h"
#include "core/util/check.h"

namespace regnet {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
// DeMoN's threshold below which a translation is not normalised.
constexpr double kMinTranslationNorm = 1e-6;

bool ValidDepth(float z) { return std::isfinite(z) && z > 0.0f; }

}  // namespace

double RotationErrorDeg(const Eigen::Matrix3d& r_gt,
                        const Eigen::Matrix3d& r_pred) {
  const double trace = (r_gt.transpose() * r_pred).trace();
  return std::acos(std::clamp((trace - 1.0) / 2.0, -1.0, 1.0)) * kRadToDeg;
}

double TranslationErrorDeg(const Eigen::Vector3d& t_gt,
                           const Eigen::Vector3d& t_pred) {
  Eigen::Vector3d a = t_gt;
  Eigen::Vector3d b = t_pred;
  if (a.norm() >= kMinTranslationNorm) a.normalize();
  if (b.norm() >= kMinTranslationNorm) b.normalize();
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * kRadToDeg;
}

MotionErrors ComputeMotionErrors(const Rigid3d& gt, const Rigid3d& pred) {
  MotionErrors e;
  e.rotation_deg = RotationErrorDeg(gt.rotation, pred.rotation);
  e.translation_deg = TranslationErrorDeg(gt.translation, pred.translation);
  return e;
}

DepthErrors ComputeDepthErrors(const ImageF& depth_gt, const ImageF& depth_pred,
                               double translation_norm_gt,
                               double translation_norm_pred) {
  REGNET_CHECK(depth_gt.width() == depth_pred.width() &&
               depth_gt.height() == depth_pred.height() &&
               depth_gt.channels() == 1 && depth_pred.channels() == 1)
      << "depth errors: ground truth " << depth_gt.width() << "x"
      << depth_gt.height() << "x" << depth_gt.channels() << " and prediction "
      << depth_pred.width() << "x" << depth_pred.height() << "x"
      << depth_pred.channels() << " must be single-channel maps of one size";
  REGNET_CHECK(translation_norm_gt > 0.0 && translation_norm_pred > 0.0 &&
               std::isfinite(translation_norm_gt) &&
               std::isfinite(translation_norm_pred))
      << "depth errors: translation norms must be finite and > 0, got "
      << translation_norm_gt << " and " << translation_norm_pred;
  double sum_inv = 0.0, sum_d = 0.0, sum_d2 = 0.0, sum_rel = 0.0;
  int n = 0;
  const float* g = depth_gt.data();
  const float* p = depth_pred.data();
  for (size_t i = 0; i < depth_gt.size(); ++i) {
    if (!ValidDepth(g[i]) || !ValidDepth(p[i])) continue;
    const double zg = g[i] / translation_norm_gt;
    const double zp = p[i] / translation_norm_pred;
    sum_inv += std::abs(1.0 / zp - 1.0 / zg);
    const double d = std::log(zp) - std::log(zg);
    sum_d += d;
    sum_d2 += d * d;
    sum_rel += std::abs(zp - zg) / zg;
    ++n;
  }
  DepthErrors e;
  e.num_valid = n;
  if (n == 0) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    e.l1_inv = e.sc_inv = e.l1_rel = nan;
    return e;
  }
  const double mean_d = sum_d / n;
  e.l1_inv = sum_inv / n;
  // Clamp tiny negative values from rounding before the square root.
  e.sc_inv = std::sqrt(std::max(0.0, sum_d2 / n - mean_d * mean_d));
  e.l1_rel = sum_rel / n;
  return e;
}

ReprojectionError ComputeReprojectionError(const ImagePair& pair,
                                           const Rigid3d& cam1_from_cam0,
                                           const ImageF& depth0) {
  const ImageF& d0 = pair.v0.depth;
  REGNET_CHECK(!d0.empty()) << "reprojection error of pair '" << pair.name
                            << "': v0 has no ground-truth depth";
  REGNET_CHECK(d0.width() == pair.v0.image.width() &&
               d0.height() == pair.v0.image.height())
      << "reprojection error of pair '" << pair.name << "': v0's depth is "
      << d0.width() << "x" << d0.height() << " but its image is "
      << pair.v0.image.width() << "x" << pair.v0.image.height();
  const ImageF& d = depth0.empty() ? d0 : depth0;
  REGNET_CHECK(d.width() == d0.width() && d.height() == d0.height() &&
               d.channels() == 1)
      << "reprojection error of pair '" << pair.name << "': the method's depth "
      << d.width() << "x" << d.height() << "x" << d.channels()
      << " must match v0's " << d0.width() << "x" << d0.height();

  const Rigid3d gt = pair.cam1_from_cam0();
  const PinholeCamera& c0 = pair.v0.camera;
  const PinholeCamera& c1 = pair.v1.camera;
  double sum = 0.0;
  int n = 0, behind = 0;
  for (int y = 0; y < d0.height(); ++y) {
    for (int x = 0; x < d0.width(); ++x) {
      const float zg = d0.at(x, y);
      const float zp = d.at(x, y);
      if (!ValidDepth(zg) || !ValidDepth(zp)) continue;
      const Eigen::Vector2d uv(x + 0.5, y + 0.5);
      const Eigen::Vector3d ray = c0.Unproject(uv, 1.0);
      const Eigen::Vector3d pg = gt * (ray * static_cast<double>(zg));
      if (!(pg.z() > 0.0)) continue;
      ++n;
      const Eigen::Vector3d pp =
          cam1_from_cam0 * (ray * static_cast<double>(zp));
      if (!(pp.z() > 0.0)) {
        ++behind;
        continue;
      }
      sum += (c1.Project(pp) - c1.Project(pg)).norm();
    }
  }
  ReprojectionError e;
  e.num_valid = n;
  e.num_behind = behind;
  if (n == 0) {
    e.mean_pixels = e.percent = std::numeric_limits<double>::quiet_NaN();
  } else if (behind > 0) {
    e.mean_pixels = e.percent = std::numeric_limits<double>::infinity();
  } else {
    e.mean_pixels = sum / n;
    e.percent = e.mean_pixels / d0.width() * 100.0;
  }
  return e;
}

double ReprojectionErrorPercent(const ImagePair& pair,
                                const Rigid3d& cam1_from_cam0,
                                const ImageF& depth0) {
  return ComputeReprojectionError(pair, cam1_from_cam0, depth0).percent;
}

RelativePoseError ComputeRelativePoseError(
    const std::vector<Rigid3d>& gt_world_from_cam,
    const std::vector<Rigid3d>& est_world_from_cam, int delta) {
  REGNET_CHECK(delta >= 1) << "relative pose error: delta must be >= 1, got "
                           << delta;
  REGNET_CHECK(gt_world_from_cam.size() == est_world_from_cam.size())
      << "relative pose error: " << gt_world_from_cam.size()
      << " ground-truth poses but " << est_world_from_cam.size()
      << " estimated ones";
  RelativePoseError rpe;
  rpe.delta = delta;
  const int n = static_cast<int>(gt_world_from_cam.size());
  double sum_t2 = 0.0, sum_r2 = 0.0;
  for (int i = 0; i + delta < n; ++i) {
    const Rigid3d& q0 = gt_world_from_cam[i];
    const Rigid3d& q1 = gt_world_from_cam[i + delta];
    const Rigid3d& p0 = est_world_from_cam[i];
    const Rigid3d& p1 = est_world_from_cam[i + delta];
    const Rigid3d e = (q0.Inverse() * q1).Inverse() * (p0.Inverse() * p1);
    sum_t2 += e.translation.squaredNorm();
    const double angle_deg = RotationAngle(e.rotation) * kRadToDeg;
    sum_r2 += angle_deg * angle_deg;
    ++rpe.num_pairs;
  }
  if (rpe.num_pairs > 0) {
    rpe.translation_rmse = std::sqrt(sum_t2 / rpe.num_pairs);
    rpe.rotation_rmse_deg = std::sqrt(sum_r2 / rpe.num_pairs);
  }
  return rpe;
}

}  // namespace regnet
