#include "core/methods/registration_verdict.h"

#include <gtest/gtest.h>

#include <string>
#include <utility>

#include "core/geometry/se3.h"
#include "core/util/check.h"
#include "tests/core/engine_test_util.h"

namespace regnet {
namespace {

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

ImageRgb8 Uniform(int w, int h, uint8_t value) {
  ImageRgb8 image(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) image.at(x, y, c) = value;
  return image;
}

// A view of unrelated content: the image turned by 180 degrees (the plane's
// smooth texture, elsewhere).
ImageRgb8 Turned(const ImageRgb8& image) {
  const int w = image.width(), h = image.height();
  ImageRgb8 out(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        out.at(x, y, c) = image.at(w - 1 - x, h - 1 - y, c);
  return out;
}

RegistrationResult Converged(const Rigid3d& pose) {
  RegistrationResult r;
  r.cam1_from_cam0 = pose;
  r.summary.termination = TerminationType::kConverged;
  return r;
}

TEST(DegenerateInput, NamesWhatIsMissing) {
  const VerdictOptions o;
  ImagePair pair = test::PlanePair(96, 72);
  EXPECT_EQ(DegenerateInputReason(pair, DepthMode::kRgbd, o), "");

  ImagePair tiny = test::PlanePair(8, 8);
  EXPECT_TRUE(Contains(DegenerateInputReason(tiny, DepthMode::kRgbd, o),
                       "v0 is 8x8 pixels"));

  ImagePair grey = pair;
  grey.v1.image = Uniform(96, 72, 128);
  EXPECT_TRUE(Contains(DegenerateInputReason(grey, DepthMode::kMono, o),
                       "v1 has no texture"));

  ImagePair no_depth = pair;
  no_depth.v0.depth = ImageF();
  EXPECT_TRUE(Contains(DegenerateInputReason(no_depth, DepthMode::kRgbd, o),
                       "v0 has 0 pixels with valid depth"));
  EXPECT_EQ(DegenerateInputReason(no_depth, DepthMode::kMono, o), "");
}

TEST(JudgeRegistration, TrustsTheGroundTruthOfARealPair) {
  const ImagePair pair = test::PlanePair(128, 96);
  const RegistrationVerdict v =
      JudgeRegistration(pair, Converged(pair.cam1_from_cam0()),
                        DepthMode::kRgbd, VerdictOptions());
  EXPECT_TRUE(v.trusted) << v.reason;
  EXPECT_TRUE(v.checked);
  EXPECT_GT(v.overlap, 0.8);
  EXPECT_LT(v.cost, 0.1 * v.unrelated_cost);
}

TEST(JudgeRegistration, RefusesAPoseThatLeavesTheView) {
  const ImagePair pair = test::PlanePair(128, 96);
  Rigid3d away = pair.cam1_from_cam0();
  away.translation.x() += 5.0;  // metres, at a 2 m plane
  const RegistrationVerdict v = JudgeRegistration(
      pair, Converged(away), DepthMode::kRgbd, VerdictOptions());
  EXPECT_FALSE(v.trusted);
  EXPECT_TRUE(Contains(v.reason, "land inside v1")) << v.reason;
}

TEST(JudgeRegistration, RefusesViewsThatDoNotMatch) {
  ImagePair pair = test::PlanePair(128, 96);
  pair.v1.image = Turned(pair.v1.image);
  const RegistrationVerdict v =
      JudgeRegistration(pair, Converged(pair.cam1_from_cam0()),
                        DepthMode::kRgbd, VerdictOptions());
  EXPECT_FALSE(v.trusted);
  EXPECT_TRUE(Contains(v.reason, "of that of unrelated views")) << v.reason;
  EXPECT_GT(v.cost, 0.75 * v.unrelated_cost);
}

TEST(JudgeRegistration, WithoutDepthOnlyTheMethodsWordCounts) {
  const ImagePair pair = test::PlanePair(96, 72);
  RegistrationResult failed = Converged(pair.cam1_from_cam0());
  failed.summary.termination = TerminationType::kFailure;
  failed.summary.message = "12 matches";
  const RegistrationVerdict f =
      JudgeRegistration(pair, failed, DepthMode::kMono, VerdictOptions());
  EXPECT_FALSE(f.trusted);
  EXPECT_TRUE(Contains(f.reason, "12 matches"));
  const RegistrationVerdict ok = JudgeRegistration(
      pair, Converged(Rigid3d()), DepthMode::kMono, VerdictOptions());
  EXPECT_TRUE(ok.trusted);
  EXPECT_FALSE(ok.checked);
}

// A stand-in method that always claims convergence at a fixed pose.
class ClaimsConvergence : public RegistrationMethod {
 public:
  explicit ClaimsConvergence(const Rigid3d& pose) : pose_(pose) {}
  std::string Name() const override { return "claims"; }
  bool RequiresDepth() const override { return false; }
  RegistrationResult Register(const ImagePair&, const Rigid3d&) override {
    ++calls;
    return Converged(pose_);
  }
  int calls = 0;

 private:
  Rigid3d pose_;
};

TEST(WithVerdict, AnUntrustedPoseIsReportedAsAFailure) {
  ImagePair pair = test::PlanePair(128, 96);
  pair.v1.image = Turned(pair.v1.image);
  auto inner = std::make_unique<ClaimsConvergence>(pair.cam1_from_cam0());
  auto method = WithVerdict(std::move(inner), DepthMode::kRgbd);
  EXPECT_EQ(method->Name(), "claims");
  const RegistrationResult r = method->Register(pair, Rigid3d());
  EXPECT_EQ(r.summary.termination, TerminationType::kFailure);
  EXPECT_TRUE(Contains(r.summary.message, "untrusted pose"));
  EXPECT_FALSE(r.verdict.trusted);
}

TEST(WithVerdict, DegenerateInputFailsBeforeTheMethodRuns) {
  ImagePair pair = test::PlanePair(96, 72);
  pair.v1.image = Uniform(96, 72, 90);
  auto inner = std::make_unique<ClaimsConvergence>(Rigid3d());
  ClaimsConvergence* seen = inner.get();
  auto method = WithVerdict(std::move(inner), DepthMode::kRgbd);
  const RegistrationResult r = method->Register(pair, Rigid3d());
  EXPECT_EQ(seen->calls, 0);
  EXPECT_EQ(r.summary.termination, TerminationType::kFailure);
  EXPECT_TRUE(Contains(r.summary.message, "degenerate input: v1 has no"));
}

TEST(WithVerdict, EveryRegisteredMethodCarriesAVerdict) {
  const ImagePair pair = test::PlanePair(128, 96);
  auto method = CreateRegistrationMethod("conventional", MethodOptions());
  Vector6d d;
  d << 0.02, 0.01, -0.01, 0.01, 0.02, -0.01;
  const RegistrationResult r =
      method->Register(pair, PerturbLeft(d, pair.cam1_from_cam0()));
  EXPECT_TRUE(r.verdict.trusted) << r.verdict.reason;
  EXPECT_TRUE(r.verdict.checked);
  ImagePair grey = pair;
  grey.v1.image = Uniform(128, 96, 128);
  EXPECT_EQ(method->Register(grey, Rigid3d()).summary.termination,
            TerminationType::kFailure);
}

}  // namespace
}  // namespace regnet
