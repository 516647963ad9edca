#include "core/solver/photometric_host_solver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>

#include "core/geometry/warp.h"
#include "core/methods/conventional_method.h"
#include "core/solver/photometric_problem.h"
#include "core/solver/photometric_pyramid.h"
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

// The Eq. 7 image gradients of f2 with replicated borders, as images.
void CentralDifferences(const ImageF& f, ImageF* gu, ImageF* gv) {
  *gu = ImageF(f.width(), f.height(), 1);
  *gv = ImageF(f.width(), f.height(), 1);
  for (int y = 0; y < f.height(); ++y) {
    for (int x = 0; x < f.width(); ++x) {
      const int xm = std::max(x - 1, 0), xp = std::min(x + 1, f.width() - 1);
      const int ym = std::max(y - 1, 0), yp = std::min(y + 1, f.height() - 1);
      gu->at(x, y) = 0.5f * (f.at(xp, y) - f.at(xm, y));
      gv->at(x, y) = 0.5f * (f.at(x, yp) - f.at(x, ym));
    }
  }
}

// The fused J row equals the sampled Eq. 7 gradient times core/warp.h's
// analytic d(u,v)/d delta, computed independently in double.
TEST(PhotometricHostSolver, JacobianRowsChainTheWarpDerivative) {
  const ImagePair pair = test::PlanePair(64, 48);
  RegistrationOptions o;
  o.num_levels = 1;
  const std::vector<PhotometricLevel> levels =
      BuildPhotometricPyramid(pair, 1, 0, 0);
  const PhotometricHostSolver solver(levels, o);
  const PhotometricLevel& l = solver.Level(0);
  ImageF gu, gv;
  CentralDifferences(l.image1, &gu, &gv);
  Vector6d d;
  d << 0.02, -0.01, 0.03, 0.01, -0.02, 0.015;
  const Rigid3d pose = PerturbLeft(d, pair.cam1_from_cam0());
  const std::vector<PhotometricTerm> terms = solver.Terms(pose, 0);
  ASSERT_EQ(static_cast<int>(terms.size()), 64 * 48);
  int checked = 0;
  for (const PhotometricTerm& t : terms) {
    const WarpPoint w = WarpPixel({t.x + 0.5, t.y + 0.5}, l.depth0.at(t.x, t.y),
                                  pose, l.camera0, l.camera1);
    float f2 = 0, su = 0, sv = 0;
    const bool inside =
        w.valid && SampleBilinear(l.image1, w.uv.x(), w.uv.y(), &f2);
    // Float rounding may flip a pixel exactly on the border.
    if (inside != t.valid) {
      EXPECT_TRUE(
          std::abs(w.uv.x() - 0.5) < 1e-3 || std::abs(w.uv.x() - 63.5) < 1e-3 ||
          std::abs(w.uv.y() - 0.5) < 1e-3 || std::abs(w.uv.y() - 47.5) < 1e-3);
      continue;
    }
    if (!inside) {
      EXPECT_EQ(t.residual, 0.0);
      EXPECT_EQ(t.jacobian.norm(), 0.0);
      continue;
    }
    SampleBilinear(gu, w.uv.x(), w.uv.y(), &su);
    SampleBilinear(gv, w.uv.x(), w.uv.y(), &sv);
    const Eigen::Matrix<double, 1, 6> expected =
        -(su * w.duv_ddelta.row(0) + sv * w.duv_ddelta.row(1));
    EXPECT_NEAR(t.residual, l.image0.at(t.x, t.y) - f2, 1e-5);
    EXPECT_LT((t.jacobian - expected).norm(), 1e-4 * expected.norm() + 1e-6)
        << "pixel " << t.x << "," << t.y << ": " << t.jacobian << " vs "
        << expected;
    ++checked;
  }
  EXPECT_GT(checked, 64 * 48 / 2);
}

// On a linear ramp f2 = a + b u + c v, bilinear sampling and the interior
// central differences are exact, so the J rows are the exact derivative of the
// host residual: finite differences must match them.
TEST(PhotometricHostSolver, JacobianRowsMatchFiniteDifferences) {
  const int w = 80, h = 60;
  PhotometricLevel l;
  l.camera0 = test::PlaneCamera(w, h);
  l.camera1 = l.camera0;
  l.image0 = ImageF(w, h, 1, 0.4f);
  l.image1 = ImageF(w, h, 1);
  l.depth0 = ImageF(w, h, 1);
  const double a = 0.1, b = 0.01, c = -0.007;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      l.image1.at(x, y) = static_cast<float>(a + b * (x + 0.5) + c * (y + 0.5));
      l.depth0.at(x, y) = static_cast<float>(1.5 + 0.01 * x - 0.005 * y);
    }
  }
  RegistrationOptions o;
  o.num_levels = 1;
  const PhotometricLevel copy = l;
  const PhotometricHostSolver solver({copy}, o);
  Vector6d d;
  d << 0.01, -0.02, 0.03, 0.02, -0.01, 0.01;
  const Rigid3d pose = SE3Exp(d);
  const std::vector<PhotometricTerm> terms = solver.Terms(pose, 0);
  const double eps = 1e-3;
  std::vector<std::vector<PhotometricTerm>> plus(6), minus(6);
  for (int i = 0; i < 6; ++i) {
    Vector6d e = Vector6d::Zero();
    e(i) = eps;
    plus[i] = solver.Terms(PerturbLeft(e, pose), 0);
    minus[i] = solver.Terms(PerturbLeft(-e, pose), 0);
  }
  int checked = 0;
  for (size_t k = 0; k < terms.size(); ++k) {
    const PhotometricTerm& t = terms[k];
    // Away from the border (replicated central differences there are not
    // the ramp's gradient).
    const WarpPoint wp =
        WarpPixel({t.x + 0.5, t.y + 0.5}, l.depth0.at(t.x, t.y), pose,
                  l.camera0, l.camera1);
    if (!wp.valid || wp.uv.x() < 3 || wp.uv.x() > w - 3 || wp.uv.y() < 3 ||
        wp.uv.y() > h - 3)
      continue;
    ASSERT_TRUE(t.valid);
    Eigen::Matrix<double, 1, 6> fd;
    for (int i = 0; i < 6; ++i) {
      ASSERT_TRUE(plus[i][k].valid && minus[i][k].valid);
      fd(i) = (plus[i][k].residual - minus[i][k].residual) / (2 * eps);
    }
    EXPECT_LT((t.jacobian - fd).norm(), 2e-3 * fd.norm() + 2e-4)
        << "pixel " << t.x << "," << t.y << ": " << t.jacobian << " vs " << fd;
    ++checked;
  }
  EXPECT_GT(checked, w * h / 2);
}

TEST(PhotometricHostSolver, ConvergesFromSmallPerturbations) {
  const ImagePair pair = test::PlanePair(96, 72);
  const Rigid3d gt = pair.cam1_from_cam0();
  // Every pixel, a gradient threshold, a point budget (96 x 72 at the finest
  // level: 3 x 3 blocks).
  const std::pair<double, int> selections[] = {
      {0.0, 0}, {0.002, 0}, {0.0, 1000}};
  for (const auto& [min_gradient, budget] : selections) {
    RegistrationOptions o;
    o.min_gradient = min_gradient;
    o.max_points_per_level = budget;
    const PhotometricProblem problem(pair, o);
    std::mt19937 rng(17);
    int converged = 0;
    for (int k = 0; k < 6; ++k) {
      const Rigid3d init = PerturbLeft(RandomPerturbation(&rng, 2.0, 0.06), gt);
      RegistrationSummary s;
      const Rigid3d out = problem.Solve(init, &s);
      ASSERT_TRUE(s.usable()) << s.BriefReport();
      EXPECT_LT(s.final_cost, s.initial_cost) << s.BriefReport();
      EXPECT_EQ(s.num_iterations, static_cast<int>(s.iterations.size()));
      for (const IterationRecord& r : s.iterations) {
        if (r.accepted) {
          EXPECT_LT(r.new_cost, r.cost);
        }
      }
      const double rot = RotationErrorDeg(out, gt);
      const double t = (out.translation - gt.translation).norm();
      EXPECT_LT(rot, RotationErrorDeg(init, gt));
      if (rot < 0.1 && t < 0.005) ++converged;
    }
    EXPECT_GE(converged, 5)
        << "min_gradient " << min_gradient << ", budget " << budget;
  }
}

// The point budget keeps, per b x b block (b the smallest that keeps at most
// the budget), the pixel with depth of largest squared central-difference
// gradient of v0's grey image; a block without depth keeps nothing. 50 rows:
// the last block row is partial.
TEST(PhotometricHostSolver, PointBudgetKeepsTheStrongestPixelOfEachBlock) {
  constexpr int kW = 64, kH = 50;
  ImagePair pair = test::PlanePair(kW, kH);
  // Block (1, 1) of the 3 x 3 grid has no depth; in block (4, 2) only its
  // flattest-looking corner pixel has depth.
  for (int y = 3; y < 6; ++y)
    for (int x = 3; x < 6; ++x) pair.v0.depth.at(x, y) = 0.0f;
  for (int y = 6; y < 9; ++y)
    for (int x = 12; x < 15; ++x)
      if (x != 14 || y != 8) pair.v0.depth.at(x, y) = 0.0f;
  const std::vector<PhotometricLevel> levels =
      BuildPhotometricPyramid(pair, 1, 0, 0);
  const ImageF& grey = levels[0].image0;
  auto gradient2 = [&](int x, int y) {
    const float du = 0.5f * (grey.at(std::min(x + 1, kW - 1), y) -
                             grey.at(std::max(x - 1, 0), y));
    const float dv = 0.5f * (grey.at(x, std::min(y + 1, kH - 1)) -
                             grey.at(x, std::max(y - 1, 0)));
    return du * du + dv * dv;
  };
  const int candidates = kW * kH - 9 - 8;
  RegistrationOptions o;
  o.num_levels = 1;
  // 3^2 * 400 >= candidates > 2^2 * 400, and 22 x 17 blocks fit: 3 x 3.
  o.max_points_per_level = 400;
  ASSERT_GT(candidates, 4 * o.max_points_per_level);
  ASSERT_LE(candidates, 9 * o.max_points_per_level);
  const PhotometricHostSolver solver(levels, o);
  const int blocks = ((kW + 2) / 3) * ((kH + 2) / 3);
  EXPECT_EQ(solver.NumSelectedPixels(0), blocks - 1);
  std::vector<int> kept_per_block(blocks, 0);
  for (const PhotometricTerm& t : solver.Terms(pair.cam1_from_cam0(), 0)) {
    const int bx = t.x / 3, by = t.y / 3;
    ++kept_per_block[by * ((kW + 2) / 3) + bx];
    ASSERT_GT(pair.v0.depth.at(t.x, t.y), 0.0f);
    for (int y = 3 * by; y < std::min(kH, 3 * by + 3); ++y) {
      for (int x = 3 * bx; x < std::min(kW, 3 * bx + 3); ++x) {
        if (pair.v0.depth.at(x, y) > 0.0f) {
          EXPECT_LE(gradient2(x, y), gradient2(t.x, t.y))
              << "pixel " << x << "," << y << " beats the kept " << t.x << ","
              << t.y;
        }
      }
    }
  }
  for (int b = 0; b < blocks; ++b)
    EXPECT_EQ(kept_per_block[b], b == 1 * ((kW + 2) / 3) + 1 ? 0 : 1)
        << "block " << b;
  const auto kept = solver.Terms(pair.cam1_from_cam0(), 0);
  EXPECT_TRUE(std::any_of(kept.begin(), kept.end(), [](const auto& t) {
    return t.x == 14 && t.y == 8;
  })) << "the only pixel with depth in its block must stay";

  // A budget at least the number of candidates keeps them all.
  o.max_points_per_level = candidates;
  EXPECT_EQ(PhotometricHostSolver(levels, o).NumSelectedPixels(0), candidates);
  o.max_points_per_level = 0;
  EXPECT_EQ(PhotometricHostSolver(levels, o).NumSelectedPixels(0), candidates);
  o.max_points_per_level = -1;
  EXPECT_THROW(o.Check(), Error);
  o.max_points_per_level = o.min_valid_pixels - 1;  // could never register
  EXPECT_THROW(o.Check(), Error);
  o.max_points_per_level = o.min_valid_pixels;
  EXPECT_NO_THROW(o.Check());
}

// Scattered candidates: more blocks hold one than candidates / b^2, and the
// block grows until the budget holds. On ties (a flat image) the first pixel
// of each block in row-major order stays.
TEST(PhotometricHostSolver, PointBudgetIsACapAndTiesKeepTheFirstPixel) {
  constexpr int kW = 64, kH = 50;
  ImagePair pair = test::PlanePair(kW, kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      if (x % 2 || y % 2) pair.v0.depth.at(x, y) = 0.0f;
  const int candidates = (kW / 2) * (kH / 2);  // 800
  RegistrationOptions o;
  o.num_levels = 1;
  // 2 x 2 blocks would do by count (800 <= 4 * 300) but each holds one
  // candidate (800 > 300); 3 x 3: 22 x 17 = 374 > 300; 4 x 4: 16 x 13 = 208.
  o.max_points_per_level = 300;
  const std::vector<PhotometricLevel> levels =
      BuildPhotometricPyramid(pair, 1, 0, 0);
  ASSERT_LE(candidates, 4 * o.max_points_per_level);
  EXPECT_EQ(PhotometricHostSolver(levels, o).NumSelectedPixels(0), 16 * 13);

  // A flat v0: every gradient is 0, so each block keeps its top-left pixel.
  ImagePair flat = test::PlanePair(kW, kH);
  for (size_t k = 0; k < flat.v0.image.size(); ++k)
    flat.v0.image.data()[k] = 90;
  o.max_points_per_level = 400;  // 3 x 3 blocks, as above
  const PhotometricHostSolver solver(BuildPhotometricPyramid(flat, 1, 0, 0), o);
  const auto terms = solver.Terms(flat.cam1_from_cam0(), 0);
  ASSERT_EQ(terms.size(), 22u * 17u);
  for (const PhotometricTerm& t : terms) {
    EXPECT_EQ(t.x % 3, 0) << t.x << "," << t.y;
    EXPECT_EQ(t.y % 3, 0) << t.x << "," << t.y;
  }
}

// Pixel selection drops flat v0 pixels only.
TEST(PhotometricHostSolver, MinGradientSelectsTexturedPixels) {
  ImagePair pair = test::PlanePair(64, 48);
  // A flat band in v0: no gradient there.
  for (int y = 10; y < 20; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c) pair.v0.image.at(x, y, c) = 128;
  RegistrationOptions o;
  o.num_levels = 1;
  o.min_gradient = 1e-4;
  const std::vector<PhotometricLevel> levels =
      BuildPhotometricPyramid(pair, 1, 0, 0);
  const PhotometricHostSolver selected(levels, o);
  // Rows 11..18 are flat in both directions (rows 10 and 19 see a textured
  // neighbour); elsewhere only the odd quantised flat pixel goes.
  EXPECT_LE(selected.NumSelectedPixels(0), 64 * 48 - 8 * 64);
  EXPECT_GE(selected.NumSelectedPixels(0), 0.9 * (64 * 48 - 8 * 64));
  for (const PhotometricTerm& t : selected.Terms(pair.cam1_from_cam0(), 0))
    EXPECT_FALSE(t.y >= 11 && t.y <= 18);
  RegistrationOptions bad;
  bad.min_gradient = -1.0;
  EXPECT_THROW(bad.Check(), Error);
}

TEST(PhotometricHostSolver, TooFewValidPixelsKeepsThePoseWithoutNaN) {
  const ImagePair pair = test::PlanePair(64, 48);
  RegistrationOptions o;
  o.num_levels = 2;
  const PhotometricProblem problem(pair, o);
  Vector6d d = Vector6d::Zero();
  d(4) = M_PI * 0.9;  // looking away: nothing projects into v1
  const Rigid3d away = SE3Exp(d);
  const CostAndStep c = problem.Evaluate(away, 0, 1e-3);
  EXPECT_FALSE(c.valid);
  EXPECT_EQ(c.num_valid, 0);
  EXPECT_TRUE(c.step.allFinite());
  RegistrationSummary s;
  const Rigid3d out = problem.Solve(away, &s);
  EXPECT_EQ(s.termination, TerminationType::kTooFewValidPixels)
      << s.BriefReport();
  EXPECT_NE(s.message.find("level 0 iteration 0: 0 valid pixels < 32"),
            std::string::npos)
      << s.message;
  EXPECT_EQ((out.ToMatrix() - away.ToMatrix()).norm(), 0.0);
  EXPECT_TRUE(std::isfinite(s.final_cost));
  EXPECT_TRUE(std::isfinite(s.initial_cost));
  EXPECT_EQ(s.num_iterations, 0);

  // No depth at all: the same, through RegisterDirect.
  ImagePair flat = pair;
  flat.v0.depth = ImageF(64, 48, 1, 0.0f);
  const RegistrationResult r = RegisterDirect(flat, pair.cam1_from_cam0(), o);
  EXPECT_EQ(r.summary.termination, TerminationType::kTooFewValidPixels);
  EXPECT_TRUE(r.cam1_from_cam0.rotation.allFinite());
  EXPECT_TRUE(std::isfinite(r.summary.final_cost));

  // Fixed-lambda mode: a step that loses valid pixels ends the pair there.
  // At the identity (nearly) every pixel of v0 lands inside v1; the first
  // step (the pose is off) moves some of the border pixels out.
  RegistrationOptions fixed = o;
  fixed.adaptive_lambda = false;
  fixed.num_levels = 1;
  fixed.min_valid_pixels =
      PhotometricProblem(pair, fixed).Evaluate(Rigid3d(), 0, 1e-3).num_valid;
  EXPECT_GT(fixed.min_valid_pixels, 64 * 48 * 9 / 10);
  const PhotometricProblem strict(pair, fixed);
  RegistrationSummary sf;
  const Rigid3d kept = strict.Solve(Rigid3d(), &sf);
  EXPECT_EQ(sf.termination, TerminationType::kTooFewValidPixels)
      << sf.BriefReport();
  EXPECT_NE(sf.message.find("level 0 iteration 0: the step leaves"),
            std::string::npos)
      << sf.message;
  EXPECT_EQ((kept.ToMatrix() - Eigen::Matrix4d::Identity()).norm(), 0.0);
  ASSERT_EQ(sf.iterations.size(), 1u);
  EXPECT_FALSE(sf.iterations[0].accepted);
  EXPECT_TRUE(std::isfinite(sf.final_cost));
}

// The cost-only pass (the last candidate of a level) and the full pass give
// the same cost, so acceptance never depends on which one was run.
TEST(PhotometricHostSolver, CostOnlyPassEqualsFullPass) {
  const ImagePair pair = test::PlanePair(96, 72);
  RegistrationOptions o;
  const PhotometricHostSolver solver(BuildPhotometricPyramid(pair, 4, 0, 0), o);
  Vector6d d;
  d << 0.04, 0.01, -0.03, 0.02, -0.01, 0.02;
  const Rigid3d pose = PerturbLeft(d, pair.cam1_from_cam0());
  for (int level = 0; level < solver.NumLevels(); ++level) {
    int n = -1;
    const double cost = solver.EvaluateCost(pose, level, &n);
    const CostAndStep full = solver.Evaluate(pose, level, 1e-3);
    ASSERT_TRUE(full.valid);
    EXPECT_EQ(n, full.num_valid);
    EXPECT_EQ(cost, full.cost) << "level " << level;
    EXPECT_GT(cost, 0.0);
  }
}

// The result does not depend on the number of threads (blocks are reduced in
// a fixed order).
TEST(PhotometricHostSolver, ThreadCountDoesNotChangeTheResult) {
  const ImagePair pair = test::PlanePair(160, 120);
  const Rigid3d gt = pair.cam1_from_cam0();
  Vector6d d;
  d << 0.03, -0.02, 0.02, 0.01, 0.02, -0.01;
  const Rigid3d init = PerturbLeft(d, gt);
  RegistrationOptions one;
  one.num_threads = 1;
  RegistrationOptions three = one;
  three.num_threads = 3;
  const RegistrationResult a = RegisterDirect(pair, init, one);
  const RegistrationResult b = RegisterDirect(pair, init, three);
  EXPECT_EQ(a.cam1_from_cam0.ToMatrix(), b.cam1_from_cam0.ToMatrix());
  EXPECT_EQ(a.summary.final_cost, b.summary.final_cost);
  EXPECT_EQ(a.summary.num_iterations, b.summary.num_iterations);
}

// The conventional method's solver options: inference, with a point budget.
TEST(PhotometricHostSolver, ConventionalMethodSolvesWithAPointBudget) {
  MethodOptions mo;
  const RegistrationOptions o = ConventionalRegistrationOptions(mo);
  EXPECT_TRUE(o.adaptive_lambda);
  EXPECT_FALSE(o.differentiable);
  EXPECT_GT(o.max_points_per_level, 0) << "conventional uses a point budget";
}

}  // namespace
}  // namespace regnet
