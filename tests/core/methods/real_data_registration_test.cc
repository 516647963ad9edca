// Real-data checks on ../shared/data/demon in RGB-D mode (ground-truth depth of
// v0): registration from small distortions lowers the reprojection error on
// most pairs, and a pair that cannot be registered is reported, never hidden.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/eval/metrics.h"
#include "core/geometry/pose_distortion.h"
#include "core/methods/registration_method.h"
#include "loaders/io/dataset.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

// Every few pairs of two DeMoN test sets: fast, but indoor scenes of both
// kinds.
std::vector<ImagePair> SubsetPairs(const std::vector<std::string>& paths) {
  std::vector<ImagePair> pairs;
  for (const std::string& path : paths) {
    auto dataset = OpenDataset(path);
    for (size_t i = 0; i < dataset->NumPairs(); i += 5) {
      pairs.push_back(dataset->ReadPair(i));
    }
  }
  return pairs;
}

struct Tally {
  int improved = 0;
  int usable = 0;
  int failures = 0;
};

Tally RegisterFromSmallDistortions(const std::string& method_name,
                                   const std::vector<ImagePair>& pairs) {
  MethodOptions options;
  options.width = 160;
  options.height = 120;
  options.iterations_per_level = 5;
  auto method = CreateRegistrationMethod(method_name, options);
  // "Small": a third of the paper's training distortion.
  DistortionOptions distortion;
  distortion.max_rotation_deg = 3.0;
  distortion.max_translation_ratio = 0.03;
  distortion.seed = 11;
  Tally tally;
  for (const ImagePair& pair : pairs) {
    SCOPED_TRACE(method_name + " on " + pair.name);
    const Rigid3d init =
        DistortedPose(pair.cam1_from_cam0(), MeanValidDepth(pair.v0.depth),
                      distortion, pair.name, 0);
    const RegistrationResult r = method->Register(pair, init);
    if (!r.summary.usable()) {
      ++tally.failures;
      EXPECT_FALSE(r.summary.message.empty());
      EXPECT_EQ(r.cam1_from_cam0.ToMatrix(), init.ToMatrix());
      continue;
    }
    ++tally.usable;
    EXPECT_TRUE(r.cam1_from_cam0.ToMatrix().allFinite());
    const double before = ReprojectionErrorPercent(pair, init);
    const double after =
        ReprojectionErrorPercent(pair, r.cam1_from_cam0, r.depth0);
    EXPECT_TRUE(std::isfinite(before));
    if (after < before) ++tally.improved;
  }
  std::printf("%s: %d of %zu pairs improved, %d failures\n",
              method_name.c_str(), tally.improved, pairs.size(),
              tally.failures);
  return tally;
}

TEST(RealDataRegistrationTest, ConventionalLowersReprojectionErrorOnMostPairs) {
  REGNET_REQUIRE_SHARED(sun3d, "data/demon/sun3d_dev.h5");
  REGNET_REQUIRE_SHARED(rgbd, "data/demon/rgbd_dev.h5");
  const std::vector<ImagePair> pairs = SubsetPairs({sun3d, rgbd});
  ASSERT_GE(pairs.size(), 6u);
  const Tally t = RegisterFromSmallDistortions("conventional", pairs);
  EXPECT_GE(t.improved, static_cast<int>(0.75 * pairs.size()))
      << t.improved << " of " << pairs.size() << " improved, " << t.failures
      << " failures";
}

TEST(RealDataRegistrationTest, OpenCvRgbdLowersReprojectionErrorOnMostPairs) {
  REGNET_REQUIRE_SHARED(sun3d, "data/demon/sun3d_dev.h5");
  REGNET_REQUIRE_SHARED(rgbd, "data/demon/rgbd_dev.h5");
  const std::vector<ImagePair> pairs = SubsetPairs({sun3d, rgbd});
  const Tally t = RegisterFromSmallDistortions("opencv-rgbd", pairs);
  EXPECT_GE(t.improved, static_cast<int>(0.6 * pairs.size()))
      << t.improved << " of " << pairs.size() << " improved, " << t.failures
      << " failures";
}

// Two TUM RGB-D pairs of a far, nearly planar ceiling under 17-26 deg of
// rotation, where PnP's iterative solver finds the mirror pose with every
// inlier behind v1 (rotation error 153-180 deg): sift-pnp registers both to
// about a degree.
TEST(RealDataRegistrationTest, SiftPnpAvoidsTheMirrorPose) {
  REGNET_REQUIRE_SHARED(rgbd, "data/demon/rgbd_dev.h5");
  auto dataset = OpenDataset(rgbd);
  auto method = CreateRegistrationMethod("sift-pnp", MethodOptions());
  for (const char* name : {"rgbd_test_00020", "rgbd_test_00028"}) {
    SCOPED_TRACE(name);
    const ImagePair pair = dataset->ReadPair(dataset->IndexOf(name));
    const RegistrationResult r = method->Register(pair, Rigid3d::Identity());
    ASSERT_TRUE(r.summary.usable()) << r.summary.message;
    EXPECT_LT(RotationErrorDeg(pair.cam1_from_cam0().rotation,
                               r.cam1_from_cam0.rotation),
              3.0);
    EXPECT_LT(ReprojectionErrorPercent(pair, r.cam1_from_cam0), 5.0);
  }
}

TEST(RealDataRegistrationTest, PairsWithoutDepthAreReportedNotHidden) {
  REGNET_REQUIRE_SHARED(rgbd, "data/demon/rgbd_dev.h5");
  ImagePair pair = OpenDataset(rgbd)->ReadPair(0);
  pair.v0.depth =
      ImageF(pair.v0.image.width(), pair.v0.image.height(), 1, 0.0f);
  pair.v1.depth = pair.v0.depth;
  MethodOptions options;
  options.width = 160;
  options.height = 120;
  const Rigid3d init(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.05, 0, 0));
  for (const char* name :
       {"conventional", "opencv-rgbd", "open3d", "sift-pnp"}) {
    SCOPED_TRACE(name);
    const RegistrationResult r =
        CreateRegistrationMethod(name, options)->Register(pair, init);
    // No valid depth: nothing to warp. The run must say so and keep the start.
    EXPECT_NE(r.summary.termination, TerminationType::kConverged);
    EXPECT_NE(r.summary.termination, TerminationType::kMaxIterations);
    EXPECT_FALSE(r.summary.message.empty());
    EXPECT_TRUE(r.cam1_from_cam0.ToMatrix().isApprox(init.ToMatrix(), 1e-6));
  }
}

}  // namespace
}  // namespace regnet
