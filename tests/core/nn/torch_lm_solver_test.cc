#include "core/nn/torch_lm_solver.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "core/methods/conventional_method.h"
#include "core/methods/registration_method.h"
#include "core/nn/torch_geometry.h"
#include "core/nn/torch_photometric_problem.h"
#include "core/solver/lm_strategy.h"
#include "core/solver/photometric_problem.h"
#include "tests/core/engine_test_util.h"

namespace regnet {
namespace {

const at::TensorOptions kDouble = at::TensorOptions().dtype(at::kDouble);

using test::RandomPerturbation;
using test::RotationErrorDeg;

TEST(RegistrationOptions, CheckRejectsBadValues) {
  RegistrationOptions o;
  EXPECT_NO_THROW(o.Check());
  o.num_levels = 0;
  EXPECT_THROW(o.Check(), Error);
  o = RegistrationOptions();
  o.lambda_down = 2.0;
  EXPECT_THROW(o.Check(), Error);
  o = RegistrationOptions();
  o.width = 10;
  EXPECT_THROW(o.Check(), Error);
}

TEST(Conventional, TexturedPlaneConvergesFromSmallPerturbations) {
  const ImagePair pair = test::PlanePair(96, 72);
  const Rigid3d gt = pair.cam1_from_cam0();
  MethodOptions mo;
  std::unique_ptr<RegistrationMethod> method =
      CreateRegistrationMethod("conventional", mo);
  EXPECT_EQ(method->Name(), "conventional");
  EXPECT_TRUE(method->RequiresDepth());
  std::mt19937 rng(11);
  int converged = 0;
  const int trials = 6;
  for (int k = 0; k < trials; ++k) {
    const Rigid3d init = PerturbLeft(RandomPerturbation(&rng, 2.0, 0.06), gt);
    const RegistrationResult r = method->Register(pair, init);
    ASSERT_TRUE(r.summary.usable()) << r.summary.BriefReport();
    const double rot0 = RotationErrorDeg(init, gt),
                 rot1 = RotationErrorDeg(r.cam1_from_cam0, gt);
    const double t1 = (r.cam1_from_cam0.translation - gt.translation).norm();
    EXPECT_LT(r.summary.final_cost, r.summary.initial_cost)
        << r.summary.BriefReport();
    EXPECT_GT(r.summary.time_ms, 0.0);
    EXPECT_FALSE(r.summary.iterations.empty());
    if (rot1 < 0.1 && t1 < 0.005) ++converged;
    EXPECT_LT(rot1, rot0) << "trial " << k << ": " << r.summary.BriefReport();
  }
  EXPECT_GE(converged, trials - 1);
}

TEST(Conventional, ResizesToTheWorkingResolution) {
  const ImagePair pair = test::PlanePair(128, 96);
  const Rigid3d gt = pair.cam1_from_cam0();
  MethodOptions mo;
  mo.width = 64;
  mo.height = 48;
  ConventionalMethod method(mo);
  EXPECT_EQ(method.options().width, 64);
  Vector6d d;
  d << 0.02, -0.01, 0.01, 0.01, 0.005, -0.01;
  const RegistrationResult r = method.Register(pair, PerturbLeft(d, gt));
  ASSERT_TRUE(r.summary.usable()) << r.summary.BriefReport();
  EXPECT_LT(RotationErrorDeg(r.cam1_from_cam0, gt), 0.3);
  EXPECT_EQ(r.depth0.width(), 128);  // the stored depth, not the working one
  PhotometricProblem problem(pair, method.options());
  EXPECT_EQ(problem.LevelWidth(problem.NumLevels() - 1), 64);
  EXPECT_EQ(problem.LevelHeight(0), 48 >> (problem.NumLevels() - 1));
}

TEST(PhotometricProblem, LmStepLowersTheCost) {
  const ImagePair pair = test::PlanePair(64, 48);
  const Rigid3d gt = pair.cam1_from_cam0();
  RegistrationOptions o;
  o.num_levels = 2;
  PhotometricProblem problem(pair, o);
  ASSERT_EQ(problem.NumLevels(), 2);
  std::mt19937 rng(5);
  for (int k = 0; k < 4; ++k) {
    const Rigid3d t = PerturbLeft(RandomPerturbation(&rng, 1.0, 0.03), gt);
    for (int level = 0; level < 2; ++level) {
      const CostAndStep a = problem.Evaluate(t, level, 1e-3);
      ASSERT_TRUE(a.valid);
      const CostAndStep b =
          problem.Evaluate(PerturbLeft(a.step, t), level, 1e-3);
      ASSERT_TRUE(b.valid);
      EXPECT_LT(b.cost, a.cost) << "trial " << k << " level " << level;
      // The step is a descent direction: g . step < 0.
      EXPECT_LT(a.gradient.dot(a.step), 0.0);
    }
  }
  // Batched evaluation agrees with single evaluation.
  const std::vector<CostAndStep> batch =
      problem.Evaluate({gt, Rigid3d()}, 1, 1e-3);
  ASSERT_EQ(batch.size(), 2u);
  EXPECT_NEAR(batch[0].cost, problem.Evaluate(gt, 1, 1e-3).cost, 1e-7);
  // At the ground truth only quantisation noise is left.
  EXPECT_LT(batch[0].cost, 1e-4);
  EXPECT_GT(batch[1].cost, batch[0].cost);
}

TEST(PhotometricProblem, TooFewValidPixelsKeepsThePose) {
  const ImagePair pair = test::PlanePair(64, 48);
  RegistrationOptions o;
  o.num_levels = 2;
  PhotometricProblem problem(pair, o);
  // Looking away: everything projects behind or outside the target.
  Vector6d d = Vector6d::Zero();
  d(4) = M_PI * 0.9;
  const Rigid3d away = SE3Exp(d);
  const CostAndStep c = problem.Evaluate(away, 0, 1e-3);
  EXPECT_FALSE(c.valid);
  EXPECT_TRUE(c.step.allFinite());
  RegistrationSummary s;
  const Rigid3d out = problem.Solve(away, &s);
  EXPECT_EQ(s.termination, TerminationType::kTooFewValidPixels)
      << s.BriefReport();
  EXPECT_FALSE(s.message.empty());
  EXPECT_LT((out.ToMatrix() - away.ToMatrix()).norm(), 1e-6);
  EXPECT_TRUE(std::isfinite(s.final_cost));
}

TEST(RegisterDirect, MissingDepthIsAFailureNotAThrow) {
  ImagePair pair = test::PlanePair(32, 24);
  pair.v0.depth = ImageF();
  RegistrationResult r;
  ASSERT_NO_THROW(r = RegisterDirect(pair, Rigid3d(), RegistrationOptions()));
  EXPECT_EQ(r.summary.termination, TerminationType::kFailure);
  EXPECT_NE(r.summary.message.find("depth"), std::string::npos);
}

// The batched tensor DampedStep and the host one (core/solver/lm_strategy.h)
// give the same step from the same H, g and lambda, for both damping types,
// a rank-deficient H included; `ok` = false gives a zero step.
TEST(DampedStep, TensorAndHostAgreeForBothDampingTypes) {
  std::mt19937 rng(12);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<Matrix6d> hessians;
  std::vector<Vector6d> gradients;
  for (int k = 0; k < 4; ++k) {
    Eigen::Matrix<double, 30, 6> j;
    for (int r = 0; r < 30; ++r)
      for (int c = 0; c < 6; ++c) j(r, c) = normal(rng) * (1.0 + 3.0 * c);
    // The last system has no support on the rotation unknowns.
    if (k == 3) j.rightCols<3>().setZero();
    hessians.push_back(j.transpose() * j / 30.0);
    Vector6d g;
    for (int c = 0; c < 6; ++c) g(c) = k == 3 && c >= 3 ? 0.0 : normal(rng);
    gradients.push_back(g);
  }
  const std::vector<double> lambdas = {0.0, 1e-3, 0.7, 1e4};
  const int64_t b = static_cast<int64_t>(hessians.size() * lambdas.size());
  at::Tensor h = at::empty({b, 6, 6}, kDouble), g = at::empty({b, 6}, kDouble),
             lam = at::empty({b}, kDouble);
  for (size_t k = 0; k < hessians.size(); ++k) {
    for (size_t l = 0; l < lambdas.size(); ++l) {
      const int64_t i = static_cast<int64_t>(k * lambdas.size() + l);
      for (int r = 0; r < 6; ++r) {
        g[i][r] = gradients[k](r);
        for (int c = 0; c < 6; ++c) h[i][r][c] = hessians[k](r, c);
      }
      lam[i] = lambdas[l];
    }
  }
  at::Tensor ok = at::ones({b}, at::kBool);
  ok[1] = false;
  for (DampingType d :
       {DampingType::kIdentity, DampingType::kHessianDiagonal}) {
    const at::Tensor steps = DampedStep(h, g, lam, ok, d);
    ASSERT_EQ(steps.scalar_type(), at::kDouble);
    for (int64_t i = 0; i < b; ++i) {
      const size_t k = i / lambdas.size(), l = i % lambdas.size();
      Vector6d tensor_step;
      for (int r = 0; r < 6; ++r) tensor_step(r) = steps[i][r].item<double>();
      if (i == 1) {
        EXPECT_EQ(tensor_step.norm(), 0.0);
        continue;
      }
      const Vector6d host_step =
          DampedStep(hessians[k], gradients[k], lambdas[l], d);
      ASSERT_TRUE(host_step.allFinite());
      EXPECT_LE((tensor_step - host_step).norm(), 1e-12 * host_step.norm())
          << "system " << k << " lambda " << lambdas[l];
    }
  }
}

// The torch solver's trace replays through LmStrategy as the host solver's
// does: per level a fresh strategy, the recorded lambda is the strategy's, the
// acceptance its verdict, and a level ends before its budget only where the
// strategy said converged.
TEST(SolveLm, TraceFollowsTheLmStrategy) {
  const ImagePair pair = test::PlanePair(96, 72);
  std::mt19937 rng(4);
  for (bool adaptive : {true, false}) {
    RegistrationOptions o;
    o.adaptive_lambda = adaptive;
    o.iterations_per_level = 8;
    const TorchPhotometricProblem problem(pair, o);
    const Rigid3d init =
        PerturbLeft(RandomPerturbation(&rng, 3.0, 0.08), pair.cam1_from_cam0());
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

// Torch-level: a batch of two where one pair cannot be registered.
TEST(SolveLm, BatchedElementsAreIndependent) {
  const ImagePair pair = test::PlanePair(48, 36);
  RegistrationOptions o;
  o.num_levels = 1;
  o.iterations_per_level = 8;
  PhotometricProblem problem(pair, o);
  // Rebuild the level as tensors (the public problem keeps them private).
  at::Tensor f1 = at::empty({1, 1, 36, 48}, at::kFloat);
  at::Tensor f2 = at::empty({1, 1, 36, 48}, at::kFloat);
  at::Tensor d0 = at::empty({1, 1, 36, 48}, at::kFloat);
  for (int y = 0; y < 36; ++y)
    for (int x = 0; x < 48; ++x) {
      f1[0][0][y][x] = pair.v0.image.at(x, y) / 255.0;
      f2[0][0][y][x] = pair.v1.image.at(x, y) / 255.0;
      d0[0][0][y][x] = pair.v0.depth.at(x, y);
    }
  LmLevel level;
  level.f1 = f1.expand({2, 1, 36, 48});
  level.f2 = f2.expand({2, 1, 36, 48});
  level.depth = d0.expand({2, 1, 36, 48});
  level.K0 = tg::CamerasToTensor({pair.v0.camera, pair.v0.camera}, at::kFloat);
  level.K1 = level.K0;
  const Rigid3d gt = pair.cam1_from_cam0();
  Vector6d d;
  d << 0.03, 0.0, -0.02, 0.0, 0.01, 0.01;
  Vector6d away = Vector6d::Zero();
  away(4) = 2.8;
  const at::Tensor init =
      tg::PosesToTensor({PerturbLeft(d, gt), SE3Exp(away)},
                        at::TensorOptions().dtype(at::kFloat));
  const LmOutput out = SolveLm({level}, init, o);
  ASSERT_EQ(out.summaries.size(), 2u);
  EXPECT_NE(out.summaries[0].termination, TerminationType::kTooFewValidPixels);
  EXPECT_EQ(out.summaries[1].termination, TerminationType::kTooFewValidPixels);
  const std::vector<Rigid3d> poses = tg::TensorToPoses(out.cam1_from_cam0);
  EXPECT_LT(RotationErrorDeg(poses[0], gt), 0.1);
  EXPECT_LT((poses[1].ToMatrix() - SE3Exp(away).ToMatrix()).norm(), 1e-5);
  EXPECT_TRUE(at::isfinite(out.cam1_from_cam0).all().item<bool>());
  ASSERT_EQ(out.level_poses.size(), 1u);
  // The trace records cost, lambda, step norm and valid pixels per iteration.
  const auto& it = out.summaries[0].iterations;
  ASSERT_FALSE(it.empty());
  EXPECT_GT(it[0].num_valid, 100);
  EXPECT_GT(it[0].step_norm, 0.0);
  EXPECT_GT(it[0].lambda, 0.0);
  for (const auto& r : it) {
    if (r.accepted) {
      EXPECT_LE(r.new_cost, r.cost);
    }
  }
}

// Without autograd, the normal equations are one pass over the valid rows of
// J (any strides); they equal the matrix products of the masked J, whatever
// J holds on invalid pixels.
TEST(NormalEquations, WithoutAutogradEqualsTheMaskedMatrixProducts) {
  at::manual_seed(5);
  const int64_t b = 3, h = 4, w = 5, c = 7;
  const at::Tensor valid = at::rand({b, 1, h, w}) > 0.3;
  const at::Tensor residual = at::randn({b, c, h, w}) * valid.to(at::kFloat);
  const at::Tensor num_valid = valid.sum({1, 2, 3});
  // A permuted layout, as a network's output viewed as [B,H,W,C,6].
  const at::Tensor jacobian =
      at::randn({b, c, 6, h, w}).permute({0, 3, 4, 1, 2});
  at::Tensor h_ref, g_ref, h_fast, g_fast;
  {
    at::AutoGradMode grad(true);
    NormalEquations(jacobian, valid, residual, num_valid, &h_ref, &g_ref);
  }
  const at::Tensor invalid = valid.logical_not().permute({0, 2, 3, 1});
  const at::Tensor poisoned =
      jacobian.clone().masked_fill_(invalid.unsqueeze(-1), NAN);
  {
    at::NoGradGuard no_grad;
    NormalEquations(poisoned, valid, residual, num_valid, &h_fast, &g_fast);
  }
  ASSERT_EQ(h_fast.sizes(), h_ref.sizes());
  ASSERT_EQ(g_fast.sizes(), g_ref.sizes());
  EXPECT_TRUE(at::allclose(h_fast, h_ref, 1e-5, 1e-6));
  EXPECT_TRUE(at::allclose(g_fast, g_ref, 1e-5, 1e-6));
  EXPECT_TRUE(at::equal(h_fast, h_fast.transpose(1, 2)));
}

// A first step evaluated by the caller gives the solve that evaluates it.
TEST(SolveLm, GivenFirstStepEqualsItsOwnEvaluation) {
  const ImagePair pair = test::PlanePair(24, 18);
  at::Tensor f1 = at::empty({1, 1, 18, 24}, at::kFloat);
  at::Tensor f2 = at::empty({1, 1, 18, 24}, at::kFloat);
  at::Tensor d0 = at::empty({1, 1, 18, 24}, at::kFloat);
  for (int y = 0; y < 18; ++y)
    for (int x = 0; x < 24; ++x) {
      f1[0][0][y][x] = pair.v0.image.at(x, y) / 255.0;
      f2[0][0][y][x] = pair.v1.image.at(x, y) / 255.0;
      d0[0][0][y][x] = pair.v0.depth.at(x, y);
    }
  LmLevel level;
  level.f1 = f1.expand({2, 1, 18, 24});
  level.f2 = f2.expand({2, 1, 18, 24});
  level.depth = d0.expand({2, 1, 18, 24});
  level.K0 = tg::CamerasToTensor({pair.v0.camera, pair.v0.camera}, at::kFloat);
  level.K1 = level.K0;
  NumericalJacobian numerical;
  level.jacobian = &numerical;
  const Rigid3d gt = pair.cam1_from_cam0();
  Vector6d d;
  d << 0.02, 0.0, -0.01, 0.0, 0.01, 0.01;
  const at::Tensor init = tg::PosesToTensor(
      {PerturbLeft(d, gt), PerturbLeft(-d, gt)}, at::TensorOptions());
  for (bool adaptive : {false, true}) {
    RegistrationOptions o;
    o.iterations_per_level = 3;
    o.adaptive_lambda = adaptive;
    o.initial_lambda = 0.05;
    at::NoGradGuard no_grad;
    const LmStep first = EvaluateLmStep(level, init, o.initial_lambda, o);
    const LmOutput reused = SolveLm({level}, init, o, &first);
    const LmOutput own = SolveLm({level}, init, o);
    EXPECT_TRUE(at::equal(reused.cam1_from_cam0, own.cam1_from_cam0))
        << "adaptive " << adaptive;
    ASSERT_EQ(reused.summaries.size(), 2u);
    for (size_t k = 0; k < 2; ++k) {
      EXPECT_EQ(reused.summaries[k].initial_cost,
                own.summaries[k].initial_cost);
      EXPECT_EQ(reused.summaries[k].final_cost, own.summaries[k].final_cost);
      EXPECT_EQ(reused.summaries[k].num_iterations,
                own.summaries[k].num_iterations);
    }
  }
}

// A tiny double-precision problem for the differentiable mode.
struct TinyProblem {
  int h = 10, w = 12;
  at::Tensor f1, f2, depth, K, init;
  TinyProblem() {
    const ImagePair pair = test::PlanePair(w, h);
    f1 = at::empty({1, 1, h, w}, kDouble);
    f2 = at::empty({1, 1, h, w}, kDouble);
    depth = at::empty({1, 1, h, w}, kDouble);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        // Smooth analytic texture instead of 8-bit values: no kinks from
        // rounding.
        f1[0][0][y][x] = std::sin(0.7 * x) + std::cos(0.5 * y);
        f2[0][0][y][x] = std::sin(0.7 * x + 0.2) + std::cos(0.5 * y - 0.1);
        depth[0][0][y][x] = pair.v0.depth.at(x, y);
      }
    K = tg::CamerasToTensor({pair.v0.camera}, kDouble);
    Vector6d d;
    d << 0.01, 0.02, -0.01, 0.01, -0.02, 0.005;
    init = tg::PosesToTensor({SE3Exp(d)}, kDouble);
  }
  RegistrationOptions Options() const {
    RegistrationOptions o;
    o.differentiable = true;
    o.adaptive_lambda = false;
    o.iterations_per_level = 2;
    o.initial_lambda = 0.1;
    o.min_valid_pixels = 10;
    return o;
  }
  at::Tensor Loss(const at::Tensor& f1_in, const at::Tensor& depth_in) const {
    LmLevel level;
    level.f1 = f1_in;
    level.f2 = f2;
    level.depth = depth_in;
    level.K0 = K;
    level.K1 = K;
    const LmOutput out = SolveLm({level}, init, Options());
    const at::Tensor weights = at::arange(16, kDouble)
                                   .view({1, 4, 4})
                                   .sin();  // a fixed random-ish readout
    return (out.cam1_from_cam0 * weights).sum();
  }
};

TEST(SolveLm, DifferentiableModeGradientsFlow) {
  TinyProblem p;
  const at::Tensor f1 = p.f1.clone().requires_grad_(true);
  const at::Tensor depth = p.depth.clone().requires_grad_(true);
  const at::Tensor loss = p.Loss(f1, depth);
  ASSERT_TRUE(loss.requires_grad());
  const auto g = torch::autograd::grad({loss}, {f1, depth});
  EXPECT_TRUE(at::isfinite(g[0]).all().item<bool>());
  EXPECT_TRUE(at::isfinite(g[1]).all().item<bool>());
  EXPECT_GT(g[0].abs().sum().item<double>(), 0.0);
  EXPECT_GT(g[1].abs().sum().item<double>(), 0.0);
  // Inference mode keeps no graph.
  RegistrationOptions o = p.Options();
  o.differentiable = false;
  LmLevel level;
  level.f1 = f1;
  level.f2 = p.f2;
  level.depth = depth;
  level.K0 = p.K;
  level.K1 = p.K;
  EXPECT_FALSE(SolveLm({level}, p.init, o).cam1_from_cam0.requires_grad());
}

TEST(SolveLm, GradcheckOnATinyProblem) {
  TinyProblem p;
  const at::Tensor f1 = p.f1.clone().requires_grad_(true);
  const at::Tensor depth = p.depth.clone().requires_grad_(true);
  const auto g = torch::autograd::grad({p.Loss(f1, depth)}, {f1, depth});
  const double eps = 1e-6;
  const int pixels[4][2] = {{3, 4}, {6, 5}, {8, 2}, {5, 7}};
  for (const auto& px : pixels) {
    const int y = px[0], x = px[1];
    for (int which = 0; which < 2; ++which) {
      at::Tensor plus_f = p.f1.clone(), minus_f = p.f1.clone();
      at::Tensor plus_d = p.depth.clone(), minus_d = p.depth.clone();
      if (which == 0) {
        plus_f[0][0][y][x] += eps;
        minus_f[0][0][y][x] -= eps;
      } else {
        plus_d[0][0][y][x] += eps;
        minus_d[0][0][y][x] -= eps;
      }
      const double fd = (p.Loss(plus_f, plus_d).item<double>() -
                         p.Loss(minus_f, minus_d).item<double>()) /
                        (2 * eps);
      const double an = g[which][0][0][y][x].item<double>();
      EXPECT_NEAR(an, fd, 1e-6 + 1e-4 * std::abs(fd))
          << (which == 0 ? "f1" : "depth") << " at " << x << "," << y;
    }
  }
}

TEST(SolveLm, JointDepthWeightsLowerTheCost) {
  const ImagePair pair = test::PlanePair(48, 36);
  const int h = 36, w = 48;
  at::Tensor f1 = at::empty({1, 1, h, w}, kDouble),
             f2 = at::empty({1, 1, h, w}, kDouble);
  at::Tensor d0 = at::empty({1, 1, h, w}, kDouble);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      f1[0][0][y][x] = pair.v0.image.at(x, y) / 255.0;
      f2[0][0][y][x] = pair.v1.image.at(x, y) / 255.0;
      d0[0][0][y][x] = pair.v0.depth.at(x, y);
    }
  LmLevel level;
  level.f1 = f1;
  level.f2 = f2;
  level.K0 = tg::CamerasToTensor({pair.v0.camera}, kDouble);
  level.K1 = level.K0;
  // Bases: the true depth and a tilt; the initial weights scale the depth
  // wrongly.
  const at::Tensor g = tg::PixelGrid(h, w, kDouble);
  level.depth_bases =
      at::cat({d0, (g.select(-1, 0) / w - 0.5).view({1, 1, h, w})}, 1);
  level.depth_weights = at::tensor({0.8, 0.2}, kDouble).view({1, 2});
  RegistrationOptions o;
  o.refine_depth_weights = true;
  o.iterations_per_level = 10;
  const at::Tensor init = tg::PosesToTensor({pair.cam1_from_cam0()}, kDouble);
  at::Tensor c0, n0;
  EvaluateCost(level, init, o, &c0, &n0);
  const LmOutput out = SolveLm({level}, init, o);
  ASSERT_TRUE(out.depth_weights.defined());
  EXPECT_EQ(out.depth_weights.sizes(), (at::IntArrayRef{1, 2}));
  EXPECT_LT(out.summaries[0].final_cost, 0.5 * c0.item<double>());
  EXPECT_EQ(out.depth.sizes(), (at::IntArrayRef{1, 1, h, w}));
  // With the pose fixed by the 6 + N step too, the tilt weight shrinks.
  EXPECT_LT(std::abs(out.depth_weights[0][1].item<double>()), 0.2);
  // Without refinement the weights only define the depth.
  o.refine_depth_weights = false;
  EXPECT_FALSE(SolveLm({level}, init, o).depth_weights.defined());
}

}  // namespace
}  // namespace regnet
