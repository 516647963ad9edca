// The `open3d` classical peer: Open3D's RGB-D odometry with the hybrid
// (photometric + geometric) term. See classical_methods.h.
#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/pipelines/odometry/Odometry.h>
#include <open3d/pipelines/odometry/OdometryOption.h>
#include <open3d/pipelines/odometry/RGBDOdometryJacobian.h>
#include <open3d/utility/Logging.h>

#include <cmath>
#include <cstring>
#include <exception>
#include <mutex>
#include <tuple>

#include "core/geometry/image_ops.h"
#include "core/geometry/pose_distortion.h"
#include "core/methods/classical_common.h"
#include "core/methods/classical_methods.h"
#include "core/util/check.h"

namespace regnet {
namespace {

open3d::geometry::Image FloatImage(const ImageF& src) {
  open3d::geometry::Image img;
  img.Prepare(src.width(), src.height(), 1, 4);
  float* dst = img.PointerAs<float>();
  for (size_t i = 0; i < src.size(); ++i) {
    const float v = src.data()[i];
    dst[i] = std::isfinite(v) && v > 0.0f ? v : 0.0f;
  }
  return img;
}

open3d::geometry::Image GreyFloatImage(const ImageRgb8& rgb) {
  const ImageF grey = GreyImage(rgb);
  open3d::geometry::Image img;
  img.Prepare(grey.width(), grey.height(), 1, 4);
  std::memcpy(img.PointerAs<float>(), grey.data(), grey.size() * sizeof(float));
  return img;
}

class Open3dMethod : public internal::TimedMethod {
 public:
  Open3dMethod(const MethodOptions& options, const ClassicalOptions& classical)
      : options_(options), classical_(classical) {
    // Open3D warns on stdout for every pair it cannot register; the summary
    // carries that instead.
    static std::once_flag quiet;
    std::call_once(quiet, [] {
      open3d::utility::SetVerbosityLevel(
          open3d::utility::VerbosityLevel::Error);
    });
  }

  std::string Name() const override { return "open3d"; }
  bool RequiresDepth() const override { return true; }

 private:
  RegistrationResult Run(const ImagePair& stored,
                         const Rigid3d& init) const override {
    try {
      SetOpenMpThreads(options_.num_threads);
      const ImagePair pair = internal::ResizePairForMethod(
          stored, options_.width, options_.height);
      if (pair.v0.depth.empty() || pair.v1.depth.empty()) {
        return internal::FailureResult(
            init, "pair '" + pair.name + "': open3d needs both views' depth");
      }
      if (pair.v0.image.width() != pair.v1.image.width() ||
          pair.v0.image.height() != pair.v1.image.height()) {
        return internal::FailureResult(
            init, "pair '" + pair.name + "': the views' sizes differ");
      }
      const double mean_depth = MeanValidDepth(pair.v0.depth);
      const double max_depth = std::max(internal::MaxValidDepth(pair.v0.depth),
                                        internal::MaxValidDepth(pair.v1.depth));
      if (mean_depth <= 0.0) {
        return internal::FailureResult(
            init, "pair '" + pair.name + "': v0 has no valid depth");
      }
      if (options_.iterations_per_level == 0) {
        RegistrationResult result;
        result.cam1_from_cam0 = init;
        result.depth0 = stored.v0.depth;
        result.summary.termination = TerminationType::kMaxIterations;
        result.summary.message = "iteration budget 0: the initial pose";
        return result;
      }
      const open3d::geometry::RGBDImage source(GreyFloatImage(pair.v0.image),
                                               FloatImage(pair.v0.depth));
      const open3d::geometry::RGBDImage target(GreyFloatImage(pair.v1.image),
                                               FloatImage(pair.v1.depth));
      // Integer pixel centres (classical_methods.h). Open3D takes one camera;
      // v0's is used for both (DeMoN pairs share intrinsics; skew is ignored).
      const PinholeCamera& c = pair.v0.camera;
      Eigen::Matrix3d k;
      k << c.fx, c.skew, c.cx - 0.5, 0.0, c.fy, c.cy - 0.5, 0.0, 0.0, 1.0;
      const open3d::camera::PinholeCameraIntrinsic intrinsic(
          pair.v0.image.width(), pair.v0.image.height(), k);
      const open3d::pipelines::odometry::OdometryOption option(
          std::vector<int>(classical_.num_levels,
                           options_.iterations_per_level),
          classical_.max_depth_diff_ratio * mean_depth, 1e-6 * mean_depth,
          1.01 * max_depth);
      bool ok = false;
      Eigen::Matrix4d motion;
      Eigen::Matrix6d information;
      std::tie(ok, motion, information) =
          open3d::pipelines::odometry::ComputeRGBDOdometry(
              source, target, intrinsic, init.ToMatrix(),
              open3d::pipelines::odometry::RGBDOdometryJacobianFromHybridTerm(),
              option);
      if (!ok || !motion.allFinite()) {
        return internal::FailureResult(
            init, "pair '" + pair.name +
                      "': Open3D RGB-D odometry found no solution (too few "
                      "correspondences)");
      }
      RegistrationResult result;
      // Open3D's motion maps source (v0) points into the target (v1) frame.
      result.cam1_from_cam0 = Rigid3d::FromMatrix(motion);
      result.depth0 = stored.v0.depth;
      result.summary.termination = TerminationType::kConverged;
      result.summary.num_iterations =
          classical_.num_levels * options_.iterations_per_level;
      result.summary.message = "Open3D RGB-D odometry (hybrid): pose found";
      return result;
    } catch (const std::exception& e) {
      return internal::FailureResult(
          init, "pair '" + stored.name + "': Open3D error: " + e.what());
    }
  }

  MethodOptions options_;
  ClassicalOptions classical_;
};

}  // namespace

std::unique_ptr<RegistrationMethod> CreateOpen3dMethod(
    const MethodOptions& options, const ClassicalOptions& classical) {
  options.Check();
  classical.Check();
  REGNET_CHECK(options.mode == DepthMode::kRgbd)
      << "method 'open3d' needs depth and cannot run in mono mode (use --mode "
         "rgbd)";
  return std::make_unique<Open3dMethod>(options, classical);
}

}  // namespace regnet
