#include "core/methods/classical_methods.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>

#include "core/eval/metrics.h"
#include "core/methods/registration_method.h"
#include "core/util/check.h"

namespace regnet {
namespace {

// A camera inside a textured box [-2, 2] x [-1.5, 1.5] x [-1, 5] (y down,
// looking along +z): several planes at different depths, so neither the
// essential matrix nor PnP is degenerate, and a multi-scale value-noise texture
// with both blobs for SIFT and smooth gradients for the photometric methods.
double Hash(int ix, int iy, int wall) {
  uint32_t h = static_cast<uint32_t>(ix) * 374761393u +
               static_cast<uint32_t>(iy) * 668265263u +
               static_cast<uint32_t>(wall) * 2246822519u;
  h = (h ^ (h >> 13)) * 1274126177u;
  return ((h ^ (h >> 16)) & 0xffffff) / static_cast<double>(0xffffff);
}

double ValueNoise(double a, double b, int wall) {
  const int ia = static_cast<int>(std::floor(a));
  const int ib = static_cast<int>(std::floor(b));
  auto smooth = [](double t) { return t * t * (3.0 - 2.0 * t); };
  const double fa = smooth(a - ia);
  const double fb = smooth(b - ib);
  const double v00 = Hash(ia, ib, wall), v10 = Hash(ia + 1, ib, wall);
  const double v01 = Hash(ia, ib + 1, wall), v11 = Hash(ia + 1, ib + 1, wall);
  return (v00 * (1 - fa) + v10 * fa) * (1 - fb) +
         (v01 * (1 - fa) + v11 * fa) * fb;
}

double Texture(const Eigen::Vector3d& p, int wall) {
  const int axis = wall / 2;
  const double a = p[(axis + 1) % 3];
  const double b = p[(axis + 2) % 3];
  return 0.5 * ValueNoise(2.5 * a, 2.5 * b, wall) +
         0.3 * ValueNoise(6.0 * a + 17.0, 6.0 * b, wall) +
         0.2 * ValueNoise(13.0 * a, 13.0 * b + 5.0, wall);
}

// Ray from inside the box: the exit point, its wall, and the ray parameter.
double CastRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d, int* wall) {
  const Eigen::Vector3d lo(-2.0, -1.5, -1.0), hi(2.0, 1.5, 5.0);
  double best = 1e30;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-12) continue;
    const double t = ((d[i] > 0 ? hi[i] : lo[i]) - o[i]) / d[i];
    if (t > 0 && t < best) {
      best = t;
      *wall = 2 * i + (d[i] > 0 ? 1 : 0);
    }
  }
  return best;
}

Frame RenderFrame(const PinholeCamera& camera, const Rigid3d& cam_from_world,
                  int width, int height) {
  Frame f;
  f.camera = camera;
  f.cam_from_world = cam_from_world;
  f.image = ImageRgb8(width, height, 3);
  f.depth = ImageF(width, height, 1);
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  const Eigen::Vector3d origin = world_from_cam.translation;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      double sum = 0.0;
      for (int s = 0; s < 4; ++s) {  // 2x2 supersampling against aliasing
        const Eigen::Vector2d uv(x + 0.25 + 0.5 * (s % 2),
                                 y + 0.25 + 0.5 * (s / 2));
        const Eigen::Vector3d ray_cam = camera.Unproject(uv, 1.0);
        const Eigen::Vector3d dir = world_from_cam.rotation * ray_cam;
        int wall = 0;
        const double t = CastRay(origin, dir, &wall);
        sum += Texture(origin + t * dir, wall);
      }
      const Eigen::Vector3d ray_cam =
          camera.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5), 1.0);
      int wall = 0;
      // Camera z of the hit: ray_cam has z = 1, so it is t itself.
      f.depth.at(x, y) = static_cast<float>(
          CastRay(origin, world_from_cam.rotation * ray_cam, &wall));
      const auto g = static_cast<uint8_t>(std::lround(255.0 * sum / 4.0));
      for (int c = 0; c < 3; ++c) f.image.at(x, y, c) = g;
    }
  }
  return f;
}

PinholeCamera TestCamera() {
  PinholeCamera c;
  c.fx = c.fy = 260.0;
  c.cx = 160.0;
  c.cy = 120.0;
  return c;
}

// v0 at the world origin; v1 moved by a known, asymmetric motion.
Rigid3d TrueMotion() {
  return Rigid3d(Eigen::AngleAxisd(3.0 * M_PI / 180.0,
                                   Eigen::Vector3d(0.2, 1.0, 0.1).normalized())
                     .toRotationMatrix(),
                 Eigen::Vector3d(-0.12, 0.04, -0.08));
}

const ImagePair& BoxPair() {
  static const ImagePair pair = [] {
    ImagePair p;
    p.name = "box";
    p.v0 = RenderFrame(TestCamera(), Rigid3d::Identity(), 320, 240);
    p.v1 = RenderFrame(TestCamera(), TrueMotion(), 320, 240);
    return p;
  }();
  return pair;
}

void ExpectRecovered(const std::string& name, const RegistrationResult& r,
                     double max_rotation_deg, double max_translation) {
  SCOPED_TRACE(name);
  ASSERT_TRUE(r.summary.usable()) << r.summary.message;
  EXPECT_EQ(r.summary.termination, TerminationType::kConverged);
  EXPECT_GT(r.summary.time_ms, 0.0);
  const Rigid3d gt = BoxPair().cam1_from_cam0();
  EXPECT_LT(RotationErrorDeg(gt.rotation, r.cam1_from_cam0.rotation),
            max_rotation_deg);
  EXPECT_LT((r.cam1_from_cam0.translation - gt.translation).norm(),
            max_translation)
      << "estimated t = " << r.cam1_from_cam0.translation.transpose();
  // The start was 3 deg and 0.15 away: the result must be much closer.
  EXPECT_LT(ReprojectionErrorPercent(BoxPair(), r.cam1_from_cam0), 0.5);
}

TEST(ClassicalMethodsTest, RgbdMethodsRecoverAKnownMotion) {
  MethodOptions options;
  options.iterations_per_level = 10;
  for (const char* name : {"opencv-rgbd", "open3d"}) {
    auto method = CreateRegistrationMethod(name, options);
    EXPECT_EQ(method->Name(), name);
    EXPECT_TRUE(method->RequiresDepth());
    const RegistrationResult r =
        method->Register(BoxPair(), Rigid3d::Identity());
    ExpectRecovered(name, r, 0.2, 0.01);
    EXPECT_EQ(r.depth0, BoxPair().v0.depth);
  }
}

TEST(ClassicalMethodsTest, SiftPnpRecoversAMetricMotion) {
  auto method = CreateRegistrationMethod("sift-pnp", MethodOptions());
  EXPECT_TRUE(method->RequiresDepth());
  ExpectRecovered("sift-pnp", method->Register(BoxPair(), Rigid3d::Identity()),
                  0.2, 0.01);
}

TEST(ClassicalMethodsTest, SiftRecoversRotationAndDirection) {
  auto method = CreateRegistrationMethod("sift", MethodOptions());
  EXPECT_FALSE(method->RequiresDepth());
  const RegistrationResult r = method->Register(BoxPair(), Rigid3d::Identity());
  ASSERT_TRUE(r.summary.usable()) << r.summary.message;
  const Rigid3d gt = BoxPair().cam1_from_cam0();
  EXPECT_LT(RotationErrorDeg(gt.rotation, r.cam1_from_cam0.rotation), 0.3);
  EXPECT_LT(TranslationErrorDeg(gt.translation, r.cam1_from_cam0.translation),
            3.0);
  EXPECT_NEAR(r.cam1_from_cam0.translation.norm(), 1.0, 1e-9);
  EXPECT_TRUE(r.depth0.empty());
}

TEST(ClassicalMethodsTest, WorkingResolutionKeepsTheMetricPose) {
  MethodOptions options;
  options.width = 160;
  options.height = 120;
  options.iterations_per_level = 10;
  for (const char* name : {"opencv-rgbd", "open3d", "sift-pnp"}) {
    auto method = CreateRegistrationMethod(name, options);
    const RegistrationResult r =
        method->Register(BoxPair(), Rigid3d::Identity());
    ExpectRecovered(std::string(name) + " at 160x120", r, 0.4, 0.02);
    // The depth a dense method reports is v0's at the stored resolution.
    if (!r.depth0.empty()) {
      EXPECT_EQ(r.depth0.width(), 320);
    }
  }
}

TEST(ClassicalMethodsTest, OdometryStartsFromTheInitialPose) {
  // A zero budget returns the initial pose unchanged (the libraries refuse
  // one).
  MethodOptions options;
  options.iterations_per_level = 0;
  const Rigid3d init(
      Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitX()).toRotationMatrix(),
      Eigen::Vector3d(0.01, 0.02, 0.03));
  for (const char* name : {"opencv-rgbd", "open3d"}) {
    SCOPED_TRACE(name);
    const RegistrationResult r =
        CreateRegistrationMethod(name, options)->Register(BoxPair(), init);
    EXPECT_EQ(r.summary.termination, TerminationType::kMaxIterations);
    EXPECT_EQ(r.cam1_from_cam0.ToMatrix(), init.ToMatrix());
  }
  // One iteration at one level cannot cover the whole motion from the identity,
  // but starting at the truth it stays there: the initial guess is used.
  options.iterations_per_level = 1;
  ClassicalOptions one_level;
  one_level.num_levels = 1;
  const Rigid3d gt = BoxPair().cam1_from_cam0();
  for (int k = 0; k < 2; ++k) {
    SCOPED_TRACE(k == 0 ? "opencv-rgbd" : "open3d");
    auto method = k == 0 ? CreateOpenCvRgbdMethod(options, one_level)
                         : CreateOpen3dMethod(options, one_level);
    const RegistrationResult from_truth = method->Register(BoxPair(), gt);
    const RegistrationResult from_identity =
        method->Register(BoxPair(), Rigid3d::Identity());
    ASSERT_TRUE(from_truth.summary.usable()) << from_truth.summary.message;
    const double err_truth =
        (from_truth.cam1_from_cam0.translation - gt.translation).norm();
    const double err_identity =
        from_identity.summary.usable()
            ? (from_identity.cam1_from_cam0.translation - gt.translation).norm()
            : gt.translation.norm();
    EXPECT_LT(err_truth, 0.01);
    EXPECT_GT(err_identity, 2.0 * err_truth);
  }
}

TEST(ClassicalMethodsTest, FailuresAreReportedAsFailures) {
  const Rigid3d init(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.1, 0, 0));
  // A textureless pair: nothing to match or align.
  ImagePair flat = BoxPair();
  flat.name = "flat";
  flat.v0.image = ImageRgb8(320, 240, 3, 128);
  flat.v1.image = ImageRgb8(320, 240, 3, 128);
  for (const char* name : {"sift", "sift-pnp", "opencv-rgbd"}) {
    SCOPED_TRACE(name);
    const RegistrationResult r =
        CreateRegistrationMethod(name, MethodOptions())->Register(flat, init);
    EXPECT_EQ(r.summary.termination, TerminationType::kFailure);
    EXPECT_NE(r.summary.message.find("pair 'flat'"), std::string::npos)
        << r.summary.message;
    EXPECT_EQ(r.cam1_from_cam0.ToMatrix(), init.ToMatrix());
  }
  // Missing or empty depth.
  ImagePair no_depth = BoxPair();
  no_depth.name = "no_depth";
  no_depth.v1.depth = ImageF();
  ImagePair zero_depth = BoxPair();
  zero_depth.name = "zero_depth";
  zero_depth.v0.depth = ImageF(320, 240, 1, 0.0f);
  zero_depth.v1.depth = ImageF(320, 240, 1, 0.0f);
  for (const char* name : {"opencv-rgbd", "open3d", "sift-pnp"}) {
    for (const ImagePair* p : {&no_depth, &zero_depth}) {
      if (std::string(name) == "sift-pnp" && p == &no_depth)
        continue;  // v0 only
      SCOPED_TRACE(std::string(name) + " " + p->name);
      const RegistrationResult r =
          CreateRegistrationMethod(name, MethodOptions())->Register(*p, init);
      EXPECT_EQ(r.summary.termination, TerminationType::kFailure);
      EXPECT_FALSE(r.summary.message.empty());
      EXPECT_EQ(r.cam1_from_cam0.ToMatrix(), init.ToMatrix());
    }
  }
}

TEST(ClassicalMethodsTest, MonoModeRefusesDepthMethods) {
  MethodOptions mono;
  mono.mode = DepthMode::kMono;
  for (const char* name : {"opencv-rgbd", "open3d", "sift-pnp"}) {
    EXPECT_THROW(CreateRegistrationMethod(name, mono), Error) << name;
  }
  EXPECT_NO_THROW(CreateRegistrationMethod("sift", mono));
  ClassicalOptions bad;
  bad.ratio_test = 1.5;
  EXPECT_THROW(CreateSiftMethod(MethodOptions(), bad), Error);
}

}  // namespace
}  // namespace regnet
