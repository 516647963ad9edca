#include "core/nn/torch_photometric_problem.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "core/geometry/se3.h"
#include "core/solver/photometric_problem.h"
#include "tests/core/engine_test_util.h"

namespace regnet {
namespace {

using test::RandomPerturbation;
using test::RotationErrorDeg;

// Relative difference of two matrices, scaled by the larger norm.
template <typename A, typename B>
double RelDiff(const A& a, const B& b) {
  return (a - b).norm() / std::max({a.norm(), b.norm(), 1e-30});
}

// The host solver and the LibTorch reference see the same pyramid; cost, valid
// count, Gauss-Newton quantities and step agree at every level (float
// rounding).
TEST(TorchPhotometricProblem, EvaluateAgreesWithTheTorchSolver) {
  const ImagePair pair = test::PlanePair(96, 72);
  const Rigid3d gt = pair.cam1_from_cam0();
  const PhotometricProblem host(pair, RegistrationOptions());
  const TorchPhotometricProblem torch(pair, RegistrationOptions());
  ASSERT_EQ(host.NumLevels(), torch.NumLevels());
  ASSERT_EQ(host.NumLevels(), 4);
  std::mt19937 rng(3);
  for (int k = 0; k < 3; ++k) {
    const Rigid3d t = PerturbLeft(RandomPerturbation(&rng, 2.0, 0.05), gt);
    for (int level = 0; level < host.NumLevels(); ++level) {
      EXPECT_EQ(host.LevelWidth(level), torch.LevelWidth(level));
      EXPECT_EQ(host.LevelHeight(level), torch.LevelHeight(level));
      const CostAndStep a = host.Evaluate(t, level, 1e-2);
      const CostAndStep b = torch.Evaluate(t, level, 1e-2);
      ASSERT_TRUE(a.valid && b.valid);
      // A pixel exactly on the border may round either way in float.
      EXPECT_NEAR(a.num_valid, b.num_valid, 2) << "level " << level;
      EXPECT_NEAR(a.cost, b.cost, 1e-4 * b.cost) << "level " << level;
      EXPECT_LT(RelDiff(a.hessian, b.hessian), 1e-3) << "level " << level;
      EXPECT_LT(RelDiff(a.gradient, b.gradient), 1e-3) << "level " << level;
      EXPECT_LT(RelDiff(a.step, b.step), 1e-3) << "level " << level;
    }
  }
}

TEST(TorchPhotometricProblem, OneIterationAgreesWithTheTorchSolver) {
  const ImagePair pair = test::PlanePair(96, 72);
  const Rigid3d gt = pair.cam1_from_cam0();
  RegistrationOptions o;
  o.num_levels = 1;
  o.iterations_per_level = 1;
  const PhotometricProblem host(pair, o);
  const TorchPhotometricProblem torch(pair, o);
  std::mt19937 rng(8);
  for (int k = 0; k < 3; ++k) {
    const Rigid3d init = PerturbLeft(RandomPerturbation(&rng, 1.5, 0.04), gt);
    RegistrationSummary sh, st;
    const Rigid3d ph = host.Solve(init, &sh);
    const Rigid3d pt = torch.Solve(init, &st);
    ASSERT_EQ(sh.iterations.size(), 1u);
    ASSERT_EQ(st.iterations.size(), 1u);
    EXPECT_TRUE(sh.iterations[0].accepted);
    EXPECT_EQ(sh.iterations[0].accepted, st.iterations[0].accepted);
    // The step moved the pose: compare the motion, not just the end points.
    const Vector6d step_h = SE3Log(ph * init.Inverse());
    const Vector6d step_t = SE3Log(pt * init.Inverse());
    EXPECT_GT(step_h.norm(), 1e-3);
    EXPECT_LT(RelDiff(step_h, step_t), 1e-3)
        << step_h.transpose() << " vs " << step_t.transpose();
    EXPECT_NEAR(sh.initial_cost, st.initial_cost, 1e-4 * st.initial_cost);
    EXPECT_NEAR(sh.final_cost, st.final_cost, 1e-4 * st.final_cost);
    EXPECT_NEAR(sh.iterations[0].num_valid, st.iterations[0].num_valid, 2);
    EXPECT_NEAR(sh.iterations[0].step_norm, st.iterations[0].step_norm,
                1e-3 * st.iterations[0].step_norm);
    EXPECT_EQ(sh.termination, st.termination);
  }
}

TEST(TorchPhotometricProblem, FullSolveAgreesWithTheTorchSolver) {
  const ImagePair pair = test::PlanePair(128, 96);
  const Rigid3d gt = pair.cam1_from_cam0();
  const PhotometricProblem host(pair, RegistrationOptions());
  const TorchPhotometricProblem torch(pair, RegistrationOptions());
  std::mt19937 rng(21);
  for (int k = 0; k < 3; ++k) {
    const Rigid3d init = PerturbLeft(RandomPerturbation(&rng, 2.0, 0.06), gt);
    RegistrationSummary sh, st;
    const Rigid3d ph = host.Solve(init, &sh);
    const Rigid3d pt = torch.Solve(init, &st);
    EXPECT_LT(RotationErrorDeg(ph, pt), 2e-3) << "trial " << k;
    EXPECT_LT((ph.translation - pt.translation).norm(), 2e-4) << "trial " << k;
    EXPECT_LT(RotationErrorDeg(ph, gt), 0.1) << sh.BriefReport();
    EXPECT_NEAR(sh.initial_cost, st.initial_cost, 1e-4 * st.initial_cost);
    EXPECT_NEAR(sh.final_cost, st.final_cost, 2e-2 * st.final_cost + 1e-7);
    // Near the minimum the relative cost change is float noise, so one may
    // stop on cost_tolerance (kConverged) and the other use its budget.
    EXPECT_TRUE(sh.termination == TerminationType::kConverged ||
                sh.termination == TerminationType::kMaxIterations)
        << sh.BriefReport();
    // The trace agrees while the cost decreases by more than float noise (the
    // last steps near the minimum may be accepted by one and not the other).
    ASSERT_FALSE(sh.iterations.empty());
    ASSERT_FALSE(st.iterations.empty());
    const size_t n = std::min<size_t>(
        3, std::min(sh.iterations.size(), st.iterations.size()));
    for (size_t i = 0; i < n; ++i) {
      const IterationRecord& a = sh.iterations[i];
      const IterationRecord& b = st.iterations[i];
      EXPECT_EQ(a.level, b.level);
      EXPECT_EQ(a.iteration, b.iteration);
      EXPECT_EQ(a.accepted, b.accepted);
      EXPECT_DOUBLE_EQ(a.lambda, b.lambda);
      EXPECT_NEAR(a.cost, b.cost, 1e-4 * b.cost);
      EXPECT_NEAR(a.num_valid, b.num_valid, 2);
    }
  }
}

}  // namespace
}  // namespace regnet
