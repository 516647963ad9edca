// The OpenCV-based classical peers (opencv-rgbd, sift, sift-pnp) and the
// helpers shared with open3d_method.cc. See classical_methods.h for what each
// one does.
#include "core/methods/classical_methods.h"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/rgbd.hpp>
#include <sstream>
#include <vector>

#include "core/geometry/image_ops.h"
#include "core/geometry/pose_distortion.h"
#include "core/methods/classical_common.h"
#include "core/util/check.h"

namespace regnet {

void ClassicalOptions::Check() const {
  REGNET_CHECK(num_levels >= 1) << "classical: num_levels must be >= 1";
  REGNET_CHECK(max_depth_diff_ratio > 0.0)
      << "classical: max_depth_diff_ratio must be > 0";
  REGNET_CHECK(max_points_part > 0.0 && max_points_part <= 1.0)
      << "classical: max_points_part must be in (0, 1]";
  REGNET_CHECK(min_gradient_magnitude >= 0.0)
      << "classical: min_gradient_magnitude must be >= 0";
  REGNET_CHECK(ratio_test > 0.0 && ratio_test <= 1.0)
      << "classical: ratio_test must be in (0, 1]";
  REGNET_CHECK(max_features >= 0) << "classical: max_features must be >= 0";
  REGNET_CHECK(min_matches >= 5) << "classical: min_matches must be >= 5";
  REGNET_CHECK(essential_threshold_px > 0.0 && pnp_threshold_px > 0.0)
      << "classical: RANSAC thresholds must be > 0";
  REGNET_CHECK(min_pnp_points >= 4) << "classical: min_pnp_points must be >= 4";
  REGNET_CHECK(ransac_confidence > 0.0 && ransac_confidence < 1.0)
      << "classical: ransac_confidence must be in (0, 1)";
  REGNET_CHECK(ransac_iterations >= 1)
      << "classical: ransac_iterations must be >= 1";
}

bool SetOpenMpThreads(int num_threads) {
  using SetFn = void (*)(int);
  // libgomp comes in with Open3D (and LibTorch); look it up rather than link
  // it.
  auto fn = reinterpret_cast<SetFn>(dlsym(RTLD_DEFAULT, "omp_set_num_threads"));
  if (fn == nullptr) return false;
  fn(std::max(1, num_threads));
  return true;
}

namespace internal {

ImagePair ResizePairForMethod(const ImagePair& pair, int width, int height) {
  if (width == 0 && height == 0) return pair;
  ImagePair out;
  out.name = pair.name;
  const Frame* in_frames[2] = {&pair.v0, &pair.v1};
  Frame* out_frames[2] = {&out.v0, &out.v1};
  for (int k = 0; k < 2; ++k) {
    const Frame& in = *in_frames[k];
    Frame& f = *out_frames[k];
    f.cam_from_world = in.cam_from_world;
    const int w0 = in.image.width();
    const int h0 = in.image.height();
    REGNET_CHECK(w0 > 0 && h0 > 0)
        << "pair '" << pair.name << "': view " << k << " has an empty image";
    f.camera = in.camera.Scaled(static_cast<double>(width) / w0,
                                static_cast<double>(height) / h0);
    if (w0 == width && h0 == height) {
      f.image = in.image;
      f.depth = in.depth;
      continue;
    }
    const bool shrink = width <= w0 && height <= h0;
    cv::Mat src(h0, w0, CV_8UC(in.image.channels()),
                const_cast<uint8_t*>(in.image.data()));
    f.image = ImageRgb8(width, height, in.image.channels());
    cv::Mat dst(height, width, CV_8UC(in.image.channels()), f.image.data());
    cv::resize(src, dst, dst.size(), 0, 0,
               shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
    if (!in.depth.empty()) {
      REGNET_CHECK(in.depth.width() == w0 && in.depth.height() == h0)
          << "pair '" << pair.name << "': view " << k << " depth is "
          << in.depth.width() << "x" << in.depth.height()
          << " but its image is " << w0 << "x" << h0;
      cv::Mat dsrc(h0, w0, CV_32FC1, const_cast<float*>(in.depth.data()));
      f.depth = ImageF(width, height, 1);
      cv::Mat ddst(height, width, CV_32FC1, f.depth.data());
      cv::resize(dsrc, ddst, ddst.size(), 0, 0, cv::INTER_NEAREST);
    }
  }
  return out;
}

double MaxValidDepth(const ImageF& depth) {
  double m = 0.0;
  for (float z : depth.vector()) {
    if (std::isfinite(z) && z > m) m = z;
  }
  return m;
}

RegistrationResult FailureResult(const Rigid3d& init,
                                 const std::string& message) {
  RegistrationResult r;
  r.cam1_from_cam0 = init;
  r.summary.termination = TerminationType::kFailure;
  r.summary.message = message;
  return r;
}

}  // namespace internal

namespace {

using internal::FailureResult;

// 8-bit grey levels (core/geometry/image_ops.h) as an OpenCV image.
cv::Mat Grey8(const ImageRgb8& rgb) {
  const ImageRgb8 grey = GreyImage8(rgb);
  return cv::Mat(grey.height(), grey.width(), CV_8UC1,
                 const_cast<uint8_t*>(grey.data()))
      .clone();
}

// CV_32FC1 depth with invalid (0, NaN, inf) values set to 0.
cv::Mat CvDepth(const ImageF& depth) {
  cv::Mat d(depth.height(), depth.width(), CV_32FC1);
  for (int y = 0; y < depth.height(); ++y) {
    float* row = d.ptr<float>(y);
    for (int x = 0; x < depth.width(); ++x) {
      const float z = depth.at(x, y);
      row[x] = std::isfinite(z) && z > 0.0f ? z : 0.0f;
    }
  }
  return d;
}

// K with the principal point moved to integer pixel centres (see the header).
cv::Mat CvCameraMatrix(const PinholeCamera& c, int type) {
  cv::Mat k = cv::Mat::eye(3, 3, CV_64F);
  k.at<double>(0, 0) = c.fx;
  k.at<double>(0, 1) = c.skew;
  k.at<double>(0, 2) = c.cx - 0.5;
  k.at<double>(1, 1) = c.fy;
  k.at<double>(1, 2) = c.cy - 0.5;
  cv::Mat out;
  k.convertTo(out, type);
  return out;
}

bool SameIntrinsics(const PinholeCamera& a, const PinholeCamera& b) {
  auto close = [](double x, double y) {
    return std::abs(x - y) <= 1e-3 * std::max({1.0, std::abs(x), std::abs(y)});
  };
  return close(a.fx, b.fx) && close(a.fy, b.fy) && close(a.cx, b.cx) &&
         close(a.cy, b.cy) && close(a.skew, b.skew);
}

cv::Mat ToCv4x4(const Rigid3d& t) {
  cv::Mat m(4, 4, CV_64F);
  const Eigen::Matrix4d e = t.ToMatrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.at<double>(r, c) = e(r, c);
  return m;
}

Rigid3d FromCvRt(const cv::Mat& r_in, const cv::Mat& t_in) {
  cv::Mat r, t;
  r_in.convertTo(r, CV_64F);
  t_in.convertTo(t, CV_64F);
  Rigid3d out;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.rotation(i, j) = r.at<double>(i, j);
    out.translation[i] = t.at<double>(i);
  }
  return out;
}

bool IsFinite(const Rigid3d& t) {
  return t.rotation.allFinite() && t.translation.allFinite();
}

// Checks shared by the RGB-D methods; returns "" or why the pair cannot run.
std::string RgbdInputProblem(const ImagePair& p) {
  std::ostringstream why;
  if (p.v0.depth.empty() || p.v1.depth.empty()) {
    why << "pair '" << p.name << "': both views need depth (v0 "
        << (p.v0.depth.empty() ? "missing" : "present") << ", v1 "
        << (p.v1.depth.empty() ? "missing" : "present") << ")";
  } else if (p.v0.image.width() != p.v1.image.width() ||
             p.v0.image.height() != p.v1.image.height()) {
    why << "pair '" << p.name << "': the views' sizes differ";
  } else if (!SameIntrinsics(p.v0.camera, p.v1.camera)) {
    why << "pair '" << p.name
        << "': the views' intrinsics differ (the library takes one camera)";
  } else if (MeanValidDepth(p.v0.depth) <= 0.0 ||
             MeanValidDepth(p.v1.depth) <= 0.0) {
    why << "pair '" << p.name << "': a view has no valid depth";
  }
  return why.str();
}

class OpenCvRgbdMethod : public internal::TimedMethod {
 public:
  OpenCvRgbdMethod(const MethodOptions& options,
                   const ClassicalOptions& classical)
      : options_(options), classical_(classical) {}

  std::string Name() const override { return "opencv-rgbd"; }
  bool RequiresDepth() const override { return true; }

 private:
  RegistrationResult Run(const ImagePair& stored,
                         const Rigid3d& init) const override {
    try {
      cv::setNumThreads(options_.num_threads);
      const ImagePair pair = internal::ResizePairForMethod(
          stored, options_.width, options_.height);
      const std::string problem = RgbdInputProblem(pair);
      if (!problem.empty()) return FailureResult(init, problem);
      const double mean_depth = MeanValidDepth(pair.v0.depth);
      const double max_depth = std::max(internal::MaxValidDepth(pair.v0.depth),
                                        internal::MaxValidDepth(pair.v1.depth));
      if (options_.iterations_per_level == 0) {
        RegistrationResult result;
        result.cam1_from_cam0 = init;
        result.depth0 = stored.v0.depth;
        result.summary.termination = TerminationType::kMaxIterations;
        result.summary.message = "iteration budget 0: the initial pose";
        return result;
      }
      const int levels = classical_.num_levels;
      cv::rgbd::RgbdOdometry odometry(
          CvCameraMatrix(pair.v0.camera, CV_32F),
          static_cast<float>(1e-6 * mean_depth),
          static_cast<float>(1.01 * max_depth),
          static_cast<float>(classical_.max_depth_diff_ratio * mean_depth),
          std::vector<int>(levels, options_.iterations_per_level),
          std::vector<float>(
              levels, static_cast<float>(classical_.min_gradient_magnitude)),
          static_cast<float>(classical_.max_points_part),
          cv::rgbd::Odometry::RIGID_BODY_MOTION);
      // OpenCV rejects results beyond 0.15 m / 15 deg by default: metres of a
      // hand-held indoor camera. Let the metrics judge instead.
      odometry.setMaxTranslation(1e30);
      odometry.setMaxRotation(1e30);
      cv::Mat rt;
      const bool ok = odometry.compute(
          Grey8(pair.v0.image), CvDepth(pair.v0.depth), cv::Mat(),
          Grey8(pair.v1.image), CvDepth(pair.v1.depth), cv::Mat(), rt,
          ToCv4x4(init));
      if (!ok || rt.empty()) {
        return FailureResult(init, "pair '" + pair.name +
                                       "': cv::rgbd::RgbdOdometry found no "
                                       "solution (too few correspondences)");
      }
      const Rigid3d pose =
          FromCvRt(rt(cv::Rect(0, 0, 3, 3)), rt(cv::Rect(3, 0, 1, 3)));
      if (!IsFinite(pose)) {
        return FailureResult(init, "pair '" + pair.name +
                                       "': cv::rgbd::RgbdOdometry returned a "
                                       "non-finite pose");
      }
      RegistrationResult result;
      result.cam1_from_cam0 = pose;
      result.depth0 = stored.v0.depth;
      result.summary.termination = TerminationType::kConverged;
      result.summary.num_iterations = levels * options_.iterations_per_level;
      result.summary.message = "cv::rgbd::RgbdOdometry: pose found";
      return result;
    } catch (const cv::Exception& e) {
      return FailureResult(
          init, "pair '" + stored.name + "': OpenCV error: " + e.what());
    } catch (const Error& e) {
      return FailureResult(init, e.what());
    }
  }

  MethodOptions options_;
  ClassicalOptions classical_;
};

// How many of the inlier points lie in front of v1 (z > 0) at the pose.
int InliersInFront(const std::vector<cv::Point3d>& object,
                   const std::vector<int>& inliers,
                   const Rigid3d& cam1_from_cam0) {
  int n = 0;
  for (int i : inliers) {
    const cv::Point3d& p = object[i];
    n += (cam1_from_cam0 * Eigen::Vector3d(p.x, p.y, p.z)).z() > 0.0;
  }
  return n;
}

// SIFT keypoints and descriptors of one grey image.
struct SiftFeatures {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

SiftFeatures DetectSift(const cv::Mat& grey, int max_features) {
  SiftFeatures f;
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(max_features);
  sift->detectAndCompute(grey, cv::noArray(), f.keypoints, f.descriptors);
  return f;
}

// Matches v0 -> v1 passing Lowe's ratio test.
std::vector<cv::DMatch> RatioMatches(const SiftFeatures& a,
                                     const SiftFeatures& b, double ratio) {
  std::vector<cv::DMatch> good;
  if (a.descriptors.empty() || b.descriptors.rows < 2) return good;
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(a.descriptors, b.descriptors, knn, 2);
  for (const auto& m : knn) {
    if (m.size() == 2 && m[0].distance < ratio * m[1].distance) {
      good.push_back(m[0]);
    }
  }
  return good;
}

class SiftMethod : public internal::TimedMethod {
 public:
  SiftMethod(const MethodOptions& options, const ClassicalOptions& classical,
             bool pnp)
      : options_(options), classical_(classical), pnp_(pnp) {}

  std::string Name() const override { return pnp_ ? "sift-pnp" : "sift"; }
  bool RequiresDepth() const override { return pnp_; }

 private:
  RegistrationResult Run(const ImagePair& stored,
                         const Rigid3d& init) const override {
    try {
      cv::setNumThreads(options_.num_threads);
      const ImagePair pair = internal::ResizePairForMethod(
          stored, options_.width, options_.height);
      if (pnp_ && pair.v0.depth.empty()) {
        return FailureResult(
            init, "pair '" + pair.name + "': sift-pnp needs v0's depth");
      }
      const SiftFeatures f0 =
          DetectSift(Grey8(pair.v0.image), classical_.max_features);
      const SiftFeatures f1 =
          DetectSift(Grey8(pair.v1.image), classical_.max_features);
      const std::vector<cv::DMatch> matches =
          RatioMatches(f0, f1, classical_.ratio_test);
      RegistrationResult result =
          pnp_ ? SolvePnp(pair, f0, f1, matches, init)
               : SolveEssential(pair, f0, f1, matches, init);
      if (result.summary.usable() && pnp_) result.depth0 = stored.v0.depth;
      return result;
    } catch (const cv::Exception& e) {
      return FailureResult(
          init, "pair '" + stored.name + "': OpenCV error: " + e.what());
    } catch (const Error& e) {
      return FailureResult(init, e.what());
    }
  }

  RegistrationResult SolveEssential(const ImagePair& pair,
                                    const SiftFeatures& f0,
                                    const SiftFeatures& f1,
                                    const std::vector<cv::DMatch>& matches,
                                    const Rigid3d& init) const {
    const int n = static_cast<int>(matches.size());
    if (n < classical_.min_matches) {
      return FailureResult(init, "pair '" + pair.name + "': " +
                                     std::to_string(n) + " SIFT matches < " +
                                     std::to_string(classical_.min_matches));
    }
    // Normalised image coordinates, each view with its own intrinsics.
    std::vector<cv::Point2d> p0, p1;
    p0.reserve(n);
    p1.reserve(n);
    for (const cv::DMatch& m : matches) {
      const cv::Point2f a = f0.keypoints[m.queryIdx].pt;
      const cv::Point2f b = f1.keypoints[m.trainIdx].pt;
      const Eigen::Vector3d ra =
          pair.v0.camera.Unproject(Eigen::Vector2d(a.x + 0.5, a.y + 0.5), 1.0);
      const Eigen::Vector3d rb =
          pair.v1.camera.Unproject(Eigen::Vector2d(b.x + 0.5, b.y + 0.5), 1.0);
      p0.emplace_back(ra.x(), ra.y());
      p1.emplace_back(rb.x(), rb.y());
    }
    const double focal = 0.25 * (pair.v0.camera.fx + pair.v0.camera.fy +
                                 pair.v1.camera.fx + pair.v1.camera.fy);
    const cv::Mat eye = cv::Mat::eye(3, 3, CV_64F);
    cv::Mat mask;
    cv::Mat e = cv::findEssentialMat(p0, p1, eye, cv::USAC_ACCURATE,
                                     classical_.ransac_confidence,
                                     classical_.essential_threshold_px / focal,
                                     classical_.ransac_iterations, mask);
    if (e.rows < 3 || e.cols != 3) {
      return FailureResult(init, "pair '" + pair.name +
                                     "': findEssentialMat found no essential "
                                     "matrix from " +
                                     std::to_string(n) + " matches");
    }
    // Several solutions may be stacked; recoverPose takes the first.
    e = e.rowRange(0, 3).clone();
    cv::Mat r, t;
    const int inliers = cv::recoverPose(e, p0, p1, eye, r, t, mask);
    if (inliers < classical_.min_matches) {
      return FailureResult(
          init, "pair '" + pair.name + "': " + std::to_string(inliers) +
                    " essential-matrix inliers in front of both "
                    "cameras < " +
                    std::to_string(classical_.min_matches));
    }
    // recoverPose: x1 = R x0 + t with |t| = 1 (cam1_from_cam0 up to scale).
    RegistrationResult result;
    result.cam1_from_cam0 = FromCvRt(r, t);
    if (!IsFinite(result.cam1_from_cam0)) {
      return FailureResult(init, "pair '" + pair.name +
                                     "': recoverPose gave a "
                                     "non-finite pose");
    }
    result.summary.termination = TerminationType::kConverged;
    result.translation_up_to_scale = true;
    result.summary.message = std::to_string(n) + " matches, " +
                             std::to_string(inliers) +
                             " inliers; translation is a unit direction";
    return result;
  }

  RegistrationResult SolvePnp(const ImagePair& pair, const SiftFeatures& f0,
                              const SiftFeatures& f1,
                              const std::vector<cv::DMatch>& matches,
                              const Rigid3d& init) const {
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    const ImageF& d0 = pair.v0.depth;
    for (const cv::DMatch& m : matches) {
      const cv::Point2f a = f0.keypoints[m.queryIdx].pt;
      // OpenCV's keypoint (x, y) lies in pixel (round(x), round(y)).
      const int px = static_cast<int>(std::lround(a.x));
      const int py = static_cast<int>(std::lround(a.y));
      if (px < 0 || py < 0 || px >= d0.width() || py >= d0.height()) continue;
      const float z = d0.at(px, py);
      if (!(std::isfinite(z) && z > 0.0f)) continue;
      const Eigen::Vector3d x0 =
          pair.v0.camera.Unproject(Eigen::Vector2d(a.x + 0.5, a.y + 0.5), z);
      object.emplace_back(x0.x(), x0.y(), x0.z());
      const cv::Point2f b = f1.keypoints[m.trainIdx].pt;
      image.emplace_back(b.x, b.y);
    }
    const int n = static_cast<int>(object.size());
    if (n < classical_.min_pnp_points) {
      return FailureResult(init, "pair '" + pair.name +
                                     "': " + std::to_string(n) +
                                     " SIFT matches with valid depth (of " +
                                     std::to_string(matches.size()) + ") < " +
                                     std::to_string(classical_.min_pnp_points));
    }
    cv::Mat rvec, tvec;
    std::vector<int> inliers;
    // SQPnP (Terzakis and Lourakis, ECCV 2020) for the samples and the
    // inliers: the iterative solver's minimisation of the image error alone
    // may return the mirror solution with every point behind v1, whose
    // projections are the same (far, nearly planar scenes).
    const bool ok = cv::solvePnPRansac(
        object, image, CvCameraMatrix(pair.v1.camera, CV_64F), cv::noArray(),
        rvec, tvec, false, classical_.ransac_iterations,
        static_cast<float>(classical_.pnp_threshold_px),
        classical_.ransac_confidence, inliers, cv::SOLVEPNP_SQPNP);
    const int num_inliers = static_cast<int>(inliers.size());
    if (!ok || num_inliers < classical_.min_pnp_points) {
      return FailureResult(init, "pair '" + pair.name +
                                     "': solvePnPRansac failed (" +
                                     std::to_string(num_inliers) +
                                     " inliers of " + std::to_string(n) + ")");
    }
    cv::Mat r;
    cv::Rodrigues(rvec, r);
    // solvePnP: x_cam1 = R x_object + t with the object in v0's camera frame.
    RegistrationResult result;
    result.cam1_from_cam0 = FromCvRt(r, tvec);
    if (!IsFinite(result.cam1_from_cam0)) {
      return FailureResult(init, "pair '" + pair.name +
                                     "': solvePnPRansac gave a "
                                     "non-finite pose");
    }
    const int in_front = InliersInFront(object, inliers, result.cam1_from_cam0);
    if (in_front < classical_.min_pnp_points) {
      return FailureResult(
          init, "pair '" + pair.name + "': solvePnPRansac's pose puts " +
                    std::to_string(num_inliers - in_front) + " of its " +
                    std::to_string(num_inliers) + " inliers behind v1");
    }
    result.summary.termination = TerminationType::kConverged;
    result.summary.message = std::to_string(n) + " lifted matches, " +
                             std::to_string(num_inliers) + " inliers";
    return result;
  }

  MethodOptions options_;
  ClassicalOptions classical_;
  bool pnp_;
};

void CheckRgbdMode(const MethodOptions& options, const char* name) {
  REGNET_CHECK(options.mode == DepthMode::kRgbd)
      << "method '" << name
      << "' needs depth and cannot run in mono mode (use --mode rgbd)";
}

}  // namespace

std::unique_ptr<RegistrationMethod> CreateOpenCvRgbdMethod(
    const MethodOptions& options, const ClassicalOptions& classical) {
  options.Check();
  classical.Check();
  CheckRgbdMode(options, "opencv-rgbd");
  return std::make_unique<OpenCvRgbdMethod>(options, classical);
}

std::unique_ptr<RegistrationMethod> CreateSiftMethod(
    const MethodOptions& options, const ClassicalOptions& classical) {
  options.Check();
  classical.Check();
  return std::make_unique<SiftMethod>(options, classical, /*pnp=*/false);
}

std::unique_ptr<RegistrationMethod> CreateSiftPnpMethod(
    const MethodOptions& options, const ClassicalOptions& classical) {
  options.Check();
  classical.Check();
  CheckRgbdMode(options, "sift-pnp");
  return std::make_unique<SiftMethod>(options, classical, /*pnp=*/true);
}

}  // namespace regnet
