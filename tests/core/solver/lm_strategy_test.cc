#include "core/solver/lm_strategy.h"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <vector>

#include "core/solver/photometric_problem.h"
#include "tests/core/engine_test_util.h"

namespace regnet {
namespace {

// H = J^T J / n of a random J and a random g.
void RandomSystem(std::mt19937* rng, Matrix6d* h, Vector6d* g) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Matrix<double, 40, 6> j;
  for (int r = 0; r < j.rows(); ++r)
    for (int c = 0; c < 6; ++c) j(r, c) = normal(*rng) * (1.0 + c);
  *h = j.transpose() * j / j.rows();
  for (int c = 0; c < 6; ++c) (*g)(c) = normal(*rng);
}

RegistrationOptions AdaptiveOptions() {
  RegistrationOptions o;
  o.initial_lambda = 1e-3;
  o.lambda_up = 10.0;
  o.lambda_down = 0.1;
  o.min_valid_pixels = 10;
  o.step_tolerance = 1e-7;
  o.cost_tolerance = 1e-7;
  return o;
}

TEST(DampedStep, SolvesTheDampedNormalEquations) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 5; ++trial) {
    Matrix6d h;
    Vector6d g;
    RandomSystem(&rng, &h, &g);
    const double eps =
        h.trace() / 6.0 * kLmRelativeRegularizer + kLmAbsoluteRegularizer;
    for (double lambda : {0.0, 1e-3, 1.0, 1e3}) {
      const Matrix6d identity = h + (lambda + eps) * Matrix6d::Identity();
      const Matrix6d marquardt =
          h + lambda * h.diagonal().asDiagonal().toDenseMatrix() +
          eps * Matrix6d::Identity();
      const Vector6d si = DampedStep(h, g, lambda, DampingType::kIdentity);
      const Vector6d sm =
          DampedStep(h, g, lambda, DampingType::kHessianDiagonal);
      EXPECT_LT((identity * si + g).norm(), 1e-10 * g.norm()) << lambda;
      EXPECT_LT((marquardt * sm + g).norm(), 1e-10 * g.norm()) << lambda;
    }
    // Heavy identity damping is gradient descent with step g / lambda.
    const Vector6d far = DampedStep(h, g, 1e8, DampingType::kIdentity);
    EXPECT_LT((far * 1e8 + g).norm(), 1e-5 * g.norm());
  }
}

TEST(DampedStep, RankDeficientHessianGivesAFiniteStep) {
  Matrix6d h = Matrix6d::Zero();
  h.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * 2.0;
  Vector6d g = Vector6d::Zero();
  g.head<3>() << 1.0, -2.0, 0.5;
  for (DampingType d :
       {DampingType::kIdentity, DampingType::kHessianDiagonal}) {
    const Vector6d step = DampedStep(h, g, 0.0, d);
    ASSERT_TRUE(step.allFinite());
    EXPECT_NEAR(step(0), -0.5, 1e-6);
    EXPECT_EQ(step.tail<3>().norm(), 0.0);
  }
  // No valid pixels at all: H = 0, g = 0.
  const Vector6d zero = DampedStep(Matrix6d::Zero(), Vector6d::Zero(), 1e-3,
                                   DampingType::kHessianDiagonal);
  EXPECT_TRUE(zero.allFinite());
  EXPECT_EQ(zero.norm(), 0.0);
}

TEST(LmStrategy, AdaptiveLambdaFallsOnAcceptAndRisesOnReject) {
  LmStrategy s(AdaptiveOptions());
  EXPECT_DOUBLE_EQ(s.lambda(), 1e-3);
  struct Step {
    double cost, new_cost;
    int num_valid;
    bool accepted;
    double lambda_after;
  };
  const std::vector<Step> steps = {
      {1.0, 0.5, 100, true, 1e-4},   // lower cost: accepted, lambda / 10
      {0.5, 0.6, 100, false, 1e-3},  // higher cost: rejected, lambda * 10
      {0.5, 0.5, 100, false, 1e-2},  // equal cost is not lower
      {0.5, 0.1, 9, false, 1e-1},    // lower, but too few valid pixels
      {0.5, 0.25, 10, true, 1e-2},   // exactly min_valid_pixels is enough
  };
  for (const Step& st : steps) {
    const LmStepVerdict v = s.Update(st.cost, st.new_cost, st.num_valid, 1.0);
    EXPECT_EQ(v.accepted, st.accepted) << st.cost << " -> " << st.new_cost;
    EXPECT_FALSE(v.converged);
    EXPECT_FALSE(v.too_few_valid_pixels);
    EXPECT_NEAR(s.lambda(), st.lambda_after, 1e-12 * st.lambda_after);
  }
}

TEST(LmStrategy, LambdaIsClampedToItsRange) {
  RegistrationOptions o = AdaptiveOptions();
  o.initial_lambda = 1e-5;
  o.min_lambda = 1e-6;
  o.max_lambda = 1e2;
  LmStrategy s(o);
  s.Update(1.0, 0.5, 100, 1.0);
  EXPECT_DOUBLE_EQ(s.lambda(), 1e-6);
  const LmStepVerdict v = s.Update(0.5, 0.25, 100, 1.0);
  EXPECT_DOUBLE_EQ(s.lambda(), 1e-6);  // at min_lambda
  EXPECT_FALSE(v.converged);
  // Rejections up to 10 max_lambda, where the level has converged.
  double expected = 1e-6;
  for (int k = 0; k < 9; ++k) {
    const LmStepVerdict r = s.Update(0.25, 1.0, 100, 1.0);
    expected *= 10.0;
    EXPECT_NEAR(s.lambda(), expected, 1e-9 * expected) << k;
    EXPECT_EQ(r.converged, expected > o.max_lambda) << k;
  }
  EXPECT_NEAR(s.lambda(), 10.0 * o.max_lambda, 1e-9 * o.max_lambda);
  s.Update(0.25, 1.0, 100, 1.0);
  EXPECT_NEAR(s.lambda(), 10.0 * o.max_lambda, 1e-9 * o.max_lambda);
}

TEST(LmStrategy, ConvergenceOnStepAndCostTolerance) {
  const RegistrationOptions o = AdaptiveOptions();
  {
    // A step below step_tolerance ends the level, accepted or not.
    LmStrategy s(o);
    EXPECT_TRUE(s.Update(1.0, 2.0, 100, 0.5 * o.step_tolerance).converged);
    LmStrategy t(o);
    EXPECT_TRUE(t.Update(1.0, 0.5, 100, 0.5 * o.step_tolerance).converged);
  }
  {
    // An accepted step that lowers the cost by less than cost_tolerance of it.
    LmStrategy s(o);
    const LmStepVerdict small =
        s.Update(1.0, 1.0 - 0.5 * o.cost_tolerance, 100, 1.0);
    EXPECT_TRUE(small.accepted);
    EXPECT_TRUE(small.converged);
    LmStrategy t(o);
    const LmStepVerdict large =
        t.Update(1.0, 1.0 - 2.0 * o.cost_tolerance, 100, 1.0);
    EXPECT_TRUE(large.accepted);
    EXPECT_FALSE(large.converged);
  }
}

TEST(LmStrategy, FixedModeTakesEveryStepWithConstantLambda) {
  RegistrationOptions o = AdaptiveOptions();
  o.adaptive_lambda = false;
  o.initial_lambda = 0.05;
  LmStrategy s(o);
  // A higher cost is taken too; no convergence test, even at a zero step.
  for (double new_cost : {0.5, 2.0, 1.0}) {
    const LmStepVerdict v = s.Update(1.0, new_cost, 100, 0.0);
    EXPECT_TRUE(v.accepted);
    EXPECT_FALSE(v.converged);
    EXPECT_FALSE(v.too_few_valid_pixels);
    EXPECT_EQ(s.lambda(), 0.05);
  }
  const LmStepVerdict stop = s.Update(1.0, 0.5, 9, 1.0);
  EXPECT_FALSE(stop.accepted);
  EXPECT_TRUE(stop.too_few_valid_pixels);
  EXPECT_EQ(s.lambda(), 0.05);
}

TEST(LmStrategy, ComputeStepUsesTheCurrentLambda) {
  std::mt19937 rng(8);
  Matrix6d h;
  Vector6d g;
  RandomSystem(&rng, &h, &g);
  for (DampingType d :
       {DampingType::kIdentity, DampingType::kHessianDiagonal}) {
    RegistrationOptions o = AdaptiveOptions();
    o.damping = d;
    LmStrategy s(o);
    s.Update(1.0, 2.0, 100, 1.0);
    EXPECT_EQ(s.ComputeStep(h, g), DampedStep(h, g, s.lambda(), d));
    EXPECT_NE(s.ComputeStep(h, g), DampedStep(h, g, o.initial_lambda, d));
  }
}

// The host solver's trace replays through the strategy: per level a fresh
// LmStrategy, the recorded lambda is the strategy's, the acceptance its
// verdict, and a level ends before its budget only where the strategy said
// converged.
TEST(LmStrategy, HostSolverTraceFollowsTheStrategy) {
  const ImagePair pair = test::PlanePair(96, 72);
  std::mt19937 rng(4);
  for (bool adaptive : {true, false}) {
    RegistrationOptions o;
    o.adaptive_lambda = adaptive;
    o.iterations_per_level = 8;
    const PhotometricProblem problem(pair, o);
    const Rigid3d init = PerturbLeft(test::RandomPerturbation(&rng, 3.0, 0.08),
                                     pair.cam1_from_cam0());
    RegistrationSummary summary;
    problem.Solve(init, &summary);
    std::map<int, std::vector<IterationRecord>> by_level;
    for (const IterationRecord& r : summary.iterations)
      by_level[r.level].push_back(r);
    ASSERT_EQ(by_level.size(), 4u);
    for (const auto& [level, records] : by_level) {
      LmStrategy strategy(o);
      LmStepVerdict verdict;
      for (size_t k = 0; k < records.size(); ++k) {
        const IterationRecord& r = records[k];
        EXPECT_EQ(r.iteration, static_cast<int>(k));
        EXPECT_EQ(r.lambda, strategy.lambda()) << level << " " << k;
        verdict = strategy.Update(r.cost, r.new_cost, r.num_valid, r.step_norm);
        EXPECT_EQ(verdict.accepted, r.accepted) << level << " " << k;
        if (k + 1 < records.size()) {
          EXPECT_FALSE(verdict.converged) << level << " " << k;
        }
      }
      if (static_cast<int>(records.size()) < o.iterations_per_level) {
        EXPECT_TRUE(verdict.converged) << "level " << level;
      }
    }
  }
}

}  // namespace
}  // namespace regnet
