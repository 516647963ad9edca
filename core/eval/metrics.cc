#include "core/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/geometry/se3.h"
#include "core/util/check.h"
#include "core/util/parallel.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define REGNET_PIXEL_ERRORS_AVX2 1
#endif

namespace regnet {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
// DeMoN's threshold below which a translation is not normalised.
constexpr double kMinTranslationNorm = 1e-6;

bool ValidDepth(float z) { return std::isfinite(z) && z > 0.0f; }

// Poses per pass over the pixels (a block of pixels stays in cache for all of
// them), pixels per block, and poses evaluated side by side (one per lane).
constexpr int kPosesPerPass = 64;
constexpr int kPixelBlock = 512;
constexpr int kPoseLanes = 4;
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

namespace {

// The depth the method used (depth0, or D0 when empty), checked against v0.
const ImageF& MethodDepth(const ImagePair& pair, const ImageF& depth0) {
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
  return d;
}

// Per pose, the error from the sum over the valid pixels.
ReprojectionError FromSum(int num_valid, int num_behind, double sum,
                          int width0) {
  ReprojectionError e;
  e.num_valid = num_valid;
  e.num_behind = num_behind;
  if (num_valid == 0) {
    e.mean_pixels = e.percent = std::numeric_limits<double>::quiet_NaN();
  } else if (num_behind > 0) {
    e.mean_pixels = e.percent = std::numeric_limits<double>::infinity();
  } else {
    e.mean_pixels = sum / num_valid;
    e.percent = e.mean_pixels / width0 * 100.0;
  }
  return e;
}

}  // namespace

namespace {

// Calls fn(xp, pg) for every pixel PROTOCOL 3 scores, in row order: both
// depths valid and the ground-truth point in front of v1 (points behind it
// are not seen by v1). xp is the pixel back-projected with the method's depth
// in cam0, pg the ground truth's point in cam1.
template <typename Fn>
void ForEachScoredPixel(const ImagePair& pair, const ImageF& depth0, Fn&& fn) {
  const ImageF& d0 = pair.v0.depth;
  const ImageF& d = MethodDepth(pair, depth0);
  const Rigid3d gt = pair.cam1_from_cam0();
  const PinholeCamera& c0 = pair.v0.camera;
  for (int y = 0; y < d0.height(); ++y) {
    for (int x = 0; x < d0.width(); ++x) {
      const float zg = d0.at(x, y);
      const float zp = d.at(x, y);
      if (!ValidDepth(zg) || !ValidDepth(zp)) continue;
      const Eigen::Vector2d uv(x + 0.5, y + 0.5);
      const Eigen::Vector3d ray = c0.Unproject(uv, 1.0);
      const Eigen::Vector3d pg = gt * (ray * static_cast<double>(zg));
      if (!(pg.z() > 0.0)) continue;
      fn(Eigen::Vector3d(ray * static_cast<double>(zp)), pg);
    }
  }
}

}  // namespace

ReprojectionError ComputeReprojectionError(const ImagePair& pair,
                                           const Rigid3d& cam1_from_cam0,
                                           const ImageF& depth0) {
  const PinholeCamera& c1 = pair.v1.camera;
  double sum = 0.0;
  int n = 0, behind = 0;
  ForEachScoredPixel(pair, depth0,
                     [&](const Eigen::Vector3d& xp, const Eigen::Vector3d& pg) {
                       ++n;
                       const Eigen::Vector3d pp = cam1_from_cam0 * xp;
                       if (!(pp.z() > 0.0)) {
                         ++behind;
                         return;
                       }
                       sum += (c1.Project(pp) - c1.Project(pg)).norm();
                     });
  return FromSum(n, behind, sum, pair.v0.depth.width());
}

ReprojectionErrorEvaluator::ReprojectionErrorEvaluator(const ImagePair& pair,
                                                       const ImageF& depth0) {
  camera1_ = pair.v1.camera;
  width0_ = pair.v0.depth.width();
  for (std::vector<double>* v : {&x_, &y_, &z_, &u_, &v_})
    v->reserve(pair.v0.depth.size());
  ForEachScoredPixel(pair, depth0,
                     [&](const Eigen::Vector3d& xp, const Eigen::Vector3d& pg) {
                       const Eigen::Vector2d uv_gt = camera1_.Project(pg);
                       x_.push_back(xp.x());
                       y_.push_back(xp.y());
                       z_.push_back(xp.z());
                       u_.push_back(uv_gt.x());
                       v_.push_back(uv_gt.y());
                     });
}

namespace {

// The poses of one group of kPoseLanes, structure of arrays: lane l holds
// pose l's rotation r[3 * row + col][l] and translation t[k][l]. Lanes past
// the last pose repeat it (their sums are unused).
struct PoseGroup {
  alignas(32) double r[9][kPoseLanes];
  alignas(32) double t[3][kPoseLanes];
};

PoseGroup MakePoseGroup(const Rigid3d* poses, int count) {
  PoseGroup g;
  for (int l = 0; l < kPoseLanes; ++l) {
    const Rigid3d& pose = poses[std::min(l, count - 1)];
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col)
        g.r[3 * row + col][l] = pose.rotation(row, col);
      g.t[row][l] = pose.translation(row);
    }
  }
  return g;
}

// For every lane's pose and pixel i < m of a block (x, y, z in cam0; u_gt,
// v_gt the ground truth's projection): adds |tau(x, T, D) - tau(x, T_gt, D0)|
// to sum[lane], in pixel order, and counts in behind[lane] the points behind
// v1 (z1 <= 0; then the pose's error is +inf whatever the sum). The
// arithmetic is Rigid3d::operator* and PinholeCamera::Project with the same
// operations in the same order, so the sums equal a per-pixel loop's.
void AccumulateScalar(const double* x, const double* y, const double* z,
                      const double* u_gt, const double* v_gt, int m,
                      const PoseGroup& g, const PinholeCamera& c1, double* sum,
                      int* behind) {
  const double fx = c1.fx, fy = c1.fy, skew = c1.skew, cx = c1.cx, cy = c1.cy;
  for (int l = 0; l < kPoseLanes; ++l) {
    const double r00 = g.r[0][l], r01 = g.r[1][l], r02 = g.r[2][l],
                 r10 = g.r[3][l], r11 = g.r[4][l], r12 = g.r[5][l],
                 r20 = g.r[6][l], r21 = g.r[7][l], r22 = g.r[8][l],
                 t0 = g.t[0][l], t1 = g.t[1][l], t2 = g.t[2][l];
    double s = sum[l];
    int n_behind = 0;
    for (int i = 0; i < m; ++i) {
      // Eigen's 3x3 product sums the first two rows left to right (its
      // packet path) and the third as a0 + (a1 + a2) (its scalar reduction).
      const double a = r00 * x[i] + r01 * y[i] + r02 * z[i] + t0;
      const double b = r10 * x[i] + r11 * y[i] + r12 * z[i] + t1;
      const double c = r20 * x[i] + (r21 * y[i] + r22 * z[i]) + t2;
      const double inv_z = 1.0 / c;
      const double du = fx * a * inv_z + skew * b * inv_z + cx - u_gt[i];
      const double dv = fy * b * inv_z + cy - v_gt[i];
      s += std::sqrt(du * du + dv * dv);
      n_behind += !(c > 0.0);
    }
    sum[l] = s;
    behind[l] += n_behind;
  }
}

#if defined(REGNET_PIXEL_ERRORS_AVX2)
// AccumulateScalar with the four pose lanes in one AVX2 register: each
// lane's operations are the scalar loop's, in its order (no FMA; the square
// root is IEEE exact in both), and the sums need no horizontal adds.
__attribute__((target("avx2"))) void AccumulateAvx2(
    const double* x, const double* y, const double* z, const double* u_gt,
    const double* v_gt, int m, const PoseGroup& g, const PinholeCamera& c1,
    double* sum, int* behind) {
  static_assert(kPoseLanes == 4, "one AVX2 register of doubles");
  const __m256d r00 = _mm256_load_pd(g.r[0]), r01 = _mm256_load_pd(g.r[1]),
                r02 = _mm256_load_pd(g.r[2]), r10 = _mm256_load_pd(g.r[3]),
                r11 = _mm256_load_pd(g.r[4]), r12 = _mm256_load_pd(g.r[5]),
                r20 = _mm256_load_pd(g.r[6]), r21 = _mm256_load_pd(g.r[7]),
                r22 = _mm256_load_pd(g.r[8]), t0 = _mm256_load_pd(g.t[0]),
                t1 = _mm256_load_pd(g.t[1]), t2 = _mm256_load_pd(g.t[2]);
  const __m256d fx = _mm256_set1_pd(c1.fx), fy = _mm256_set1_pd(c1.fy),
                skew = _mm256_set1_pd(c1.skew), cx = _mm256_set1_pd(c1.cx),
                cy = _mm256_set1_pd(c1.cy), one = _mm256_set1_pd(1.0),
                zero = _mm256_setzero_pd();
  __m256d s = _mm256_loadu_pd(sum), n_behind = zero;
  for (int i = 0; i < m; ++i) {
    const __m256d xi = _mm256_broadcast_sd(x + i),
                  yi = _mm256_broadcast_sd(y + i),
                  zi = _mm256_broadcast_sd(z + i);
    const __m256d a = _mm256_add_pd(
        _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(r00, xi), _mm256_mul_pd(r01, yi)),
            _mm256_mul_pd(r02, zi)),
        t0);
    const __m256d b = _mm256_add_pd(
        _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(r10, xi), _mm256_mul_pd(r11, yi)),
            _mm256_mul_pd(r12, zi)),
        t1);
    const __m256d c = _mm256_add_pd(
        _mm256_add_pd(
            _mm256_mul_pd(r20, xi),
            _mm256_add_pd(_mm256_mul_pd(r21, yi), _mm256_mul_pd(r22, zi))),
        t2);
    const __m256d inv_z = _mm256_div_pd(one, c);
    const __m256d du = _mm256_sub_pd(
        _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(_mm256_mul_pd(fx, a), inv_z),
                          _mm256_mul_pd(_mm256_mul_pd(skew, b), inv_z)),
            cx),
        _mm256_broadcast_sd(u_gt + i));
    const __m256d dv = _mm256_sub_pd(
        _mm256_add_pd(_mm256_mul_pd(_mm256_mul_pd(fy, b), inv_z), cy),
        _mm256_broadcast_sd(v_gt + i));
    s = _mm256_add_pd(s, _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(du, du),
                                                      _mm256_mul_pd(dv, dv))));
    // !(c > 0), NaN included.
    n_behind = _mm256_add_pd(
        n_behind, _mm256_and_pd(_mm256_cmp_pd(c, zero, _CMP_NGT_UQ), one));
  }
  _mm256_storeu_pd(sum, s);
  alignas(32) double counts[kPoseLanes];
  _mm256_store_pd(counts, n_behind);
  for (int l = 0; l < kPoseLanes; ++l) behind[l] += static_cast<int>(counts[l]);
}

bool HasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}
#endif

// AccumulateAvx2 where the CPU has AVX2, else AccumulateScalar (the same
// sums).
void Accumulate(const double* x, const double* y, const double* z,
                const double* u_gt, const double* v_gt, int m,
                const PoseGroup& g, const PinholeCamera& c1, double* sum,
                int* behind) {
#if defined(REGNET_PIXEL_ERRORS_AVX2)
  if (HasAvx2()) {
    AccumulateAvx2(x, y, z, u_gt, v_gt, m, g, c1, sum, behind);
    return;
  }
#endif
  AccumulateScalar(x, y, z, u_gt, v_gt, m, g, c1, sum, behind);
}

}  // namespace

std::vector<ReprojectionError> ReprojectionErrorEvaluator::Compute(
    const std::vector<Rigid3d>& poses, int num_threads) const {
  const int num_poses = static_cast<int>(poses.size());
  const int n = static_cast<int>(x_.size());
  std::vector<ReprojectionError> out(num_poses);
  const int passes = (num_poses + kPosesPerPass - 1) / kPosesPerPass;
  // Each pass takes up to kPosesPerPass poses through the pixels block by
  // block (a block stays in cache for all of them); every pose's sum still
  // runs over the pixels in order.
  ParallelFor(passes, num_threads, [&](int pass) {
    const int first = pass * kPosesPerPass;
    const int count = std::min(num_poses, first + kPosesPerPass) - first;
    const int groups = (count + kPoseLanes - 1) / kPoseLanes;
    std::vector<PoseGroup> group(groups);
    for (int k = 0; k < groups; ++k) {
      const int lane0 = first + k * kPoseLanes;
      group[k] = MakePoseGroup(&poses[lane0],
                               std::min(kPoseLanes, first + count - lane0));
    }
    std::vector<double> sum(groups * kPoseLanes, 0.0);
    std::vector<int> behind(groups * kPoseLanes, 0);
    for (int b0 = 0; b0 < n; b0 += kPixelBlock) {
      const int m = std::min(n, b0 + kPixelBlock) - b0;
      for (int k = 0; k < groups; ++k) {
        Accumulate(x_.data() + b0, y_.data() + b0, z_.data() + b0,
                   u_.data() + b0, v_.data() + b0, m, group[k], camera1_,
                   sum.data() + k * kPoseLanes, behind.data() + k * kPoseLanes);
      }
    }
    for (int k = 0; k < count; ++k)
      out[first + k] = FromSum(n, behind[k], sum[k], width0_);
  });
  return out;
}

ReprojectionError ReprojectionErrorEvaluator::Compute(
    const Rigid3d& cam1_from_cam0) const {
  return Compute(std::vector<Rigid3d>{cam1_from_cam0}, 1)[0];
}

std::vector<double> ReprojectionErrorEvaluator::Percent(
    const std::vector<Rigid3d>& poses, int num_threads) const {
  const std::vector<ReprojectionError> errors = Compute(poses, num_threads);
  std::vector<double> out(errors.size());
  for (size_t i = 0; i < errors.size(); ++i) out[i] = errors[i].percent;
  return out;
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
