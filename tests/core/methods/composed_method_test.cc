#include "core/methods/composed_method.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <utility>

#include "core/geometry/se3.h"
#include "core/util/check.h"
#include "tests/core/engine_test_util.h"

namespace regnet {
namespace {

using test::RotationErrorDeg;

// A stand-in stage: returns a fixed pose (or fails) and records its start.
class FixedMethod : public RegistrationMethod {
 public:
  FixedMethod(std::string name, const Rigid3d& pose, bool fail,
              Rigid3d* start_seen)
      : name_(std::move(name)), pose_(pose), fail_(fail), start_(start_seen) {}
  std::string Name() const override { return name_; }
  bool RequiresDepth() const override { return false; }
  RegistrationResult Register(const ImagePair&, const Rigid3d& init) override {
    if (start_ != nullptr) *start_ = init;
    RegistrationResult r;
    r.cam1_from_cam0 = fail_ ? init : pose_;
    r.summary.termination =
        fail_ ? TerminationType::kFailure : TerminationType::kConverged;
    r.summary.message = fail_ ? name_ + " found too few matches" : "";
    return r;
  }

 private:
  std::string name_;
  Rigid3d pose_;
  bool fail_;
  Rigid3d* start_;
};

// A pose about 0.8 deg and 1 cm from the plane pair's ground truth: its
// photometric cost is clearly above the ground truth's, and it moves the
// pixels by about 1 % of the width (inside a refinement's basin).
Rigid3d Off(const Rigid3d& gt) {
  Vector6d d;
  d << 0.01, 0.0, 0.0, 0.0, 0.014, 0.0;
  return PerturbLeft(d, gt);
}

struct Stages {
  Rigid3d a_pose, b_pose;
  bool a_fails = false, b_fails = false;
};

RegistrationResult RunComposed(const ImagePair& pair, const Rigid3d& init,
                               const Stages& s, Rigid3d* b_start) {
  ComposedMethod m(
      std::make_unique<FixedMethod>("a", s.a_pose, s.a_fails, nullptr),
      std::make_unique<FixedMethod>("b", s.b_pose, s.b_fails, b_start),
      ComposedMethodOptions());
  EXPECT_EQ(m.Name(), "a+b");
  return m.Register(pair, init);
}

class ComposedMethodTest : public ::testing::Test {
 protected:
  const ImagePair pair = test::PlanePair(96, 72);
  const Rigid3d gt = pair.cam1_from_cam0();
  const Rigid3d init = Rigid3d();
};

TEST_F(ComposedMethodTest, SecondStageStartsFromTheFirstAndIsKept) {
  Rigid3d b_start;
  const RegistrationResult r =
      RunComposed(pair, init, {Off(gt), gt, false, false}, &b_start);
  EXPECT_LT(RotationErrorDeg(b_start, Off(gt)), 1e-9);
  EXPECT_EQ(r.kept_stage, 1);
  EXPECT_LT(RotationErrorDeg(r.cam1_from_cam0, gt), 1e-9);
  ASSERT_EQ(r.stages.size(), 2u);
  EXPECT_EQ(r.stages[0].method, "a");
  EXPECT_EQ(r.stages[0].start, "init");
  EXPECT_EQ(r.stages[1].method, "b");
  EXPECT_EQ(r.stages[1].start, "a");
  EXPECT_TRUE(r.stages[0].check_valid && r.stages[1].check_valid);
  EXPECT_LT(r.stages[1].check_cost, r.stages[0].check_cost);
  EXPECT_TRUE(r.summary.usable());
}

TEST_F(ComposedMethodTest, FailedFirstStageLetsTheSecondStartFromInit) {
  Rigid3d b_start = gt;
  const RegistrationResult r =
      RunComposed(pair, init, {gt, gt, true, false}, &b_start);
  EXPECT_LT(RotationErrorDeg(b_start, init), 1e-12);
  EXPECT_LT((b_start.translation - init.translation).norm(), 1e-12);
  EXPECT_EQ(r.stages[1].start, "init");
  EXPECT_EQ(r.kept_stage, 1);
  EXPECT_NE(r.summary.message.find("a failed"), std::string::npos)
      << r.summary.message;
}

TEST_F(ComposedMethodTest, FirstStageWorseThanInitIsNotTheStart) {
  // A "succeeds" at a pose whose cost is above the initial pose's (here the
  // initial pose is the ground truth): B starts from the initial pose.
  Rigid3d b_start;
  Vector6d far;
  far << 0.2, 0.1, 0.0, 0.1, 0.2, 0.0;
  const RegistrationResult r =
      RunComposed(pair, gt, {PerturbLeft(far, gt), gt, false, false}, &b_start);
  EXPECT_LT(RotationErrorDeg(b_start, gt), 1e-12);
  EXPECT_EQ(r.stages[1].start, "init");
  EXPECT_EQ(r.kept_stage, 1);
}

TEST_F(ComposedMethodTest, SecondStageThatRaisesTheCostKeepsTheFirst) {
  const RegistrationResult r =
      RunComposed(pair, init, {gt, Off(gt), false, false}, nullptr);
  EXPECT_EQ(r.kept_stage, 0);
  EXPECT_LT(RotationErrorDeg(r.cam1_from_cam0, gt), 1e-9);
  EXPECT_NE(r.summary.message.find("b raised the photometric cost"),
            std::string::npos)
      << r.summary.message;
}

TEST_F(ComposedMethodTest, SecondStageThatLeavesTheBasinKeepsTheFirst) {
  // A is about 3 deg off and trusted (better than the initial pose); B's
  // ground truth is cheaper but moves the pixels by more than 2 % of the
  // width: not a refinement of A, so A is kept.
  Vector6d d;
  d << 0.0, 0.0, 0.0, 0.0, 0.05, 0.0;
  const Rigid3d a = PerturbLeft(d, gt);
  const RegistrationResult r =
      RunComposed(pair, init, {a, gt, false, false}, nullptr);
  EXPECT_EQ(r.stages[1].start, "a");
  EXPECT_EQ(r.kept_stage, 0);
  EXPECT_LT(RotationErrorDeg(r.cam1_from_cam0, a), 1e-9);
}

TEST_F(ComposedMethodTest, FailedSecondStageKeepsTheFirst) {
  const RegistrationResult r =
      RunComposed(pair, init, {gt, gt, false, true}, nullptr);
  EXPECT_EQ(r.kept_stage, 0);
  EXPECT_TRUE(r.summary.usable());
  EXPECT_NE(r.summary.message.find("b failed"), std::string::npos);
}

TEST_F(ComposedMethodTest, BothFailingIsAFailureAtTheInitialPose) {
  const RegistrationResult r =
      RunComposed(pair, init, {gt, gt, true, true}, nullptr);
  EXPECT_EQ(r.kept_stage, -1);
  EXPECT_EQ(r.summary.termination, TerminationType::kFailure);
  EXPECT_LT(RotationErrorDeg(r.cam1_from_cam0, init), 1e-12);
}

TEST_F(ComposedMethodTest, MonocularWithoutDepthTrustsTheStages) {
  // No depth anywhere: no photometric check, so a successful B is kept even
  // though its pose is off.
  ComposedMethodOptions o;
  o.mode = DepthMode::kMono;
  ComposedMethod m(std::make_unique<FixedMethod>("a", gt, false, nullptr),
                   std::make_unique<FixedMethod>("b", Off(gt), false, nullptr),
                   o);
  const RegistrationResult r = m.Register(pair, init);
  EXPECT_EQ(r.kept_stage, 1);
  EXPECT_FALSE(r.stages[1].check_valid);
}

// A FixedMethod that also returns the depth it refined and the depth its
// refinement started from, as the learned methods do in mono mode.
class DepthMethod : public FixedMethod {
 public:
  DepthMethod(std::string name, const Rigid3d& pose, ImageF depth,
              ImageF initial_depth)
      : FixedMethod(std::move(name), pose, false, nullptr),
        depth_(std::move(depth)),
        initial_depth_(std::move(initial_depth)) {}
  RegistrationResult Register(const ImagePair& pair,
                              const Rigid3d& init) override {
    RegistrationResult r = FixedMethod::Register(pair, init);
    r.depth0 = depth_;
    r.initial_depth0 = initial_depth_;
    return r;
  }

 private:
  ImageF depth_, initial_depth_;
};

// Mono mode: both depths come from the stage whose depth the result uses, so
// that they describe one refinement.
TEST_F(ComposedMethodTest, DepthAndInitialDepthComeFromOneStage) {
  ComposedMethodOptions o;
  o.mode = DepthMode::kMono;
  const ImageF initial(pair.v0.depth.width(), pair.v0.depth.height(), 1, 1.0f);
  ComposedMethod kept_b(
      std::make_unique<FixedMethod>("a", Off(gt), false, nullptr),
      std::make_unique<DepthMethod>("b", gt, pair.v0.depth, initial), o);
  const RegistrationResult r = kept_b.Register(pair, init);
  EXPECT_EQ(r.kept_stage, 1);
  EXPECT_EQ(r.depth0, pair.v0.depth);
  EXPECT_EQ(r.initial_depth0, initial);

  // B raises the photometric cost: A's pose is kept, and A returned no depth.
  ComposedMethod kept_a(
      std::make_unique<FixedMethod>("a", gt, false, nullptr),
      std::make_unique<DepthMethod>("b", Off(gt), pair.v0.depth, initial), o);
  const RegistrationResult ra = kept_a.Register(pair, init);
  EXPECT_EQ(ra.kept_stage, 0);
  EXPECT_TRUE(ra.depth0.empty());
  EXPECT_TRUE(ra.initial_depth0.empty());
}

TEST(ComposedMethod, RegistryBuildsCompositionsAndRefusesBadNames) {
  MethodOptions o;
  std::unique_ptr<RegistrationMethod> m =
      CreateRegistrationMethod("sift-pnp+conventional", o);
  EXPECT_EQ(m->Name(), "sift-pnp+conventional");
  EXPECT_TRUE(m->RequiresDepth());
  EXPECT_THROW(CreateRegistrationMethod("sift+", o), Error);
  EXPECT_THROW(CreateRegistrationMethod("+sift", o), Error);
  EXPECT_THROW(CreateRegistrationMethod("sift+sift-pnp+conventional", o),
               Error);
  EXPECT_THROW(CreateRegistrationMethod("sift+bogus", o), Error);
}

TEST(ComposedMethod, RealStagesRefineAFeatureStartOnAPlane) {
  const ImagePair pair = test::PlanePair(128, 96);
  MethodOptions o;
  std::unique_ptr<RegistrationMethod> m =
      CreateRegistrationMethod("conventional+conventional", o);
  Vector6d d;
  d << 0.03, -0.02, 0.02, 0.02, -0.03, 0.02;
  const Rigid3d init = PerturbLeft(d, pair.cam1_from_cam0());
  const RegistrationResult r = m->Register(pair, init);
  ASSERT_EQ(r.stages.size(), 2u);
  EXPECT_GE(r.kept_stage, 0);
  EXPECT_LT(RotationErrorDeg(r.cam1_from_cam0, pair.cam1_from_cam0()), 0.1)
      << r.summary.message;
  EXPECT_GT(r.summary.time_ms, 0.0);
}

}  // namespace
}  // namespace regnet
