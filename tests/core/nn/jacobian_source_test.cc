#include "core/nn/jacobian_source.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "core/geometry/se3.h"
#include "core/nn/torch_geometry.h"

namespace regnet {
namespace {

const at::TensorOptions kDouble = at::TensorOptions().dtype(at::kDouble);

// A smooth 2-channel image [1,2,h,w] sampled at pixel centres.
at::Tensor SmoothFeatures(int h, int w) {
  const at::Tensor g = tg::PixelGrid(h, w, kDouble);
  const at::Tensor u = g.select(-1, 0), v = g.select(-1, 1);
  const at::Tensor c0 =
      at::sin(0.21 * u) + at::cos(0.17 * v) + 0.5 * at::sin(0.1 * (u + v));
  const at::Tensor c1 = at::cos(0.13 * u - 0.19 * v);
  return at::stack({c0, c1}, 0).unsqueeze(0);
}

PinholeCamera Cam(int w, int h) {
  PinholeCamera c;
  c.fx = c.fy = 0.9 * w;
  c.cx = 0.5 * w;
  c.cy = 0.5 * h;
  return c;
}

TEST(NumericalFeatureGradient, ExactOnALinearRamp) {
  const int h = 8, w = 10;
  const at::Tensor g = tg::PixelGrid(h, w, kDouble);
  const at::Tensor f = (0.3 * g.select(-1, 0) - 0.7 * g.select(-1, 1) + 2.0)
                           .unsqueeze(0)
                           .unsqueeze(0);
  at::Tensor uv = at::empty({1, 1, 3, 2}, kDouble);
  const double pts[3][2] = {{2.3, 3.9}, {5.0, 1.5}, {7.7, 5.2}};
  for (int i = 0; i < 3; ++i) {
    uv[0][0][i][0] = pts[i][0];
    uv[0][0][i][1] = pts[i][1];
  }
  const at::Tensor d = NumericalFeatureGradient(f, uv);  // [1,1,3,1,2]
  ASSERT_EQ(d.sizes(), (at::IntArrayRef{1, 1, 3, 1, 2}));
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(d[0][0][i][0][0].item<double>(), 0.3, 1e-12);
    EXPECT_NEAR(d[0][0][i][0][1].item<double>(), -0.7, 1e-12);
  }
}

TEST(FeaturesWithCentralDifferences, SamplesLikeTheFourTapGradient) {
  const int h = 9, w = 11;
  const at::Tensor f = SmoothFeatures(h, w);  // C = 2
  const at::Tensor uv =
      at::stack({1.5 + at::rand({1, 5, 7}, kDouble) * (w - 3.0 - 1e-9),
                 1.5 + at::rand({1, 5, 7}, kDouble) * (h - 3.0 - 1e-9)},
                -1);
  const at::Tensor s =
      tg::SampleBilinear(FeaturesWithCentralDifferences(f), uv);
  ASSERT_EQ(s.size(1), 6);
  const at::Tensor ref = NumericalFeatureGradient(f, uv);  // [1,5,7,2,2]
  const at::Tensor fast = at::stack({s.narrow(1, 2, 2), s.narrow(1, 4, 2)}, -1)
                              .permute({0, 2, 3, 1, 4});
  EXPECT_LT((fast - ref).abs().max().item<double>(), 1e-12);
  EXPECT_LT((s.narrow(1, 0, 2) - tg::SampleBilinear(f, uv))
                .abs()
                .max()
                .item<double>(),
            1e-12);
}

TEST(ChainPoseJacobian, IsMinusTheChainRule) {
  const at::Tensor df = at::randn({2, 3, 4, 5, 2}, kDouble);
  const at::Tensor duv = at::randn({2, 3, 4, 2, 6}, kDouble);
  const at::Tensor j = ChainPoseJacobian(df, duv);
  ASSERT_EQ(j.sizes(), (at::IntArrayRef{2, 3, 4, 5, 6}));
  const double ref = -(df[1][2][3][4][0] * duv[1][2][3][0][5] +
                       df[1][2][3][4][1] * duv[1][2][3][1][5])
                          .item<double>();
  EXPECT_NEAR(j[1][2][3][4][5].item<double>(), ref, 1e-12);
}

// The one-pass CPU path gives the tensor expression's floats bit for bit, on
// the strided views the solver hands it (the f2 gradient and the JPN output
// are permuted views), with and without the learned correction; inputs that
// need gradients take the tensor expression.
TEST(ChainPoseJacobian, OnePassEqualsTheTensorExpressionBitForBit) {
  const at::Tensor df =
      at::randn({3, 5, 4, 7, 2}, at::kFloat).permute({0, 2, 3, 1, 4});
  const at::Tensor duv = at::randn({3, 4, 7, 2, 6}, at::kDouble);
  const at::Tensor corr =
      at::randn({3, 5, 6, 4, 7}, at::kFloat).permute({0, 3, 4, 1, 2});
  ASSERT_FALSE(df.is_contiguous());
  EXPECT_TRUE(at::equal(
      ChainPoseJacobian(df, duv),
      internal::ChainPoseJacobianTensorOps(df, duv, at::Tensor(), 0.0)));
  EXPECT_TRUE(
      at::equal(ChainPoseJacobian(df, duv, corr, 0.01),
                internal::ChainPoseJacobianTensorOps(df, duv, corr, 0.01)));
  // Autograd: the correction's gradient is the scale, everywhere.
  const at::Tensor leaf = corr.detach().clone().requires_grad_(true);
  ChainPoseJacobian(df, duv, leaf, 0.5).sum().backward();
  EXPECT_TRUE(at::allclose(leaf.grad(), at::full_like(leaf, 0.5)));
}

// r(T) = f1 - f2(tau(x, T, D)) on a smooth image; its finite-difference
// Jacobian is what Eq. 5 + 7 approximate.
struct Problem {
  int h = 36, w = 48;
  at::Tensor f2, depth, K, pose;
  Problem() {
    f2 = SmoothFeatures(h, w);
    depth =
        at::full({1, 1, h, w}, 2.0, kDouble) +
        0.2 * tg::PixelGrid(h, w, kDouble).select(-1, 0).view({1, 1, h, w}) / w;
    K = tg::CamerasToTensor({Cam(w, h)}, kDouble);
    Vector6d d;
    d << 0.02, -0.01, 0.03, 0.01, -0.015, 0.01;
    pose = tg::PosesToTensor({SE3Exp(d)}, kDouble);
  }
  at::Tensor Residual(const at::Tensor& p, const at::Tensor& dep) const {
    const tg::WarpResult r = tg::WarpDepthMap(dep, p, K, K, w, h);
    return -tg::SampleBilinear(f2, r.uv);  // f1 = 0: only f2(tau) matters
  }
  // Interior pixels whose warp stays two pixels away from the border.
  at::Tensor Interior(const tg::WarpResult& r) const {
    const at::Tensor u = r.uv.select(-1, 0), v = r.uv.select(-1, 1);
    return (u > 2.5) & (u < w - 2.5) & (v > 2.5) & (v < h - 2.5);  // [1,h,w]
  }
};

TEST(NumericalJacobian, ApproximatesTheResidualJacobian) {
  Problem p;
  const tg::WarpResult r =
      tg::WarpDepthMap(p.depth, p.pose, p.K, p.K, p.w, p.h);
  WarpState s;
  s.f2 = p.f2;
  s.uv = r.uv;
  s.duv_ddelta = r.duv_ddelta;
  s.valid = r.valid;
  NumericalJacobian nj;
  EXPECT_EQ(nj.Name(), "numerical");
  const at::Tensor j = nj.PoseJacobian(s);  // [1,h,w,2,6]
  ASSERT_EQ(j.sizes(), (at::IntArrayRef{1, p.h, p.w, 2, 6}));
  const at::Tensor mask =
      p.Interior(r).unsqueeze(-1).to(at::kDouble);  // [1,h,w,1]
  ASSERT_GT(mask.sum().item<double>(), p.h * p.w / 2);
  const double eps = 1e-6;
  for (int i = 0; i < 6; ++i) {
    at::Tensor e = at::zeros({1, 6}, kDouble);
    e[0][i] = eps;
    const at::Tensor fd = (p.Residual(tg::PerturbLeft(e, p.pose), p.depth) -
                           p.Residual(tg::PerturbLeft(-e, p.pose), p.depth)) /
                          (2 * eps);                          // [1,2,h,w]
    const at::Tensor fd_l = fd.permute({0, 2, 3, 1}) * mask;  // [1,h,w,2]
    const at::Tensor j_l = j.select(-1, i) * mask;
    const double rel = ((j_l - fd_l).norm() / fd_l.norm()).item<double>();
    // Central differences one pixel apart of a bilinear image of a smooth
    // function: a few per cent off the exact derivative.
    EXPECT_LT(rel, 0.08) << "column " << i;
  }
}

TEST(DepthBasisJacobian, MatchesFiniteDifferences) {
  Problem p;
  const int n = 3;
  const at::Tensor g = tg::PixelGrid(p.h, p.w, kDouble);
  const at::Tensor bases =
      at::stack({at::ones({p.h, p.w}, kDouble), g.select(-1, 0) / p.w,
                 g.select(-1, 1) / p.h - 0.5},
                0)
          .unsqueeze(0);  // [1,3,h,w]
  const at::Tensor weights = at::tensor({2.0, 0.3, -0.2}, kDouble).unsqueeze(0);
  const at::Tensor depth = DepthFromBasis(bases, weights);
  ASSERT_EQ(depth.sizes(), (at::IntArrayRef{1, 1, p.h, p.w}));
  EXPECT_GT(depth.min().item<double>(), 0.0);
  const tg::WarpResult r = tg::WarpDepthMap(depth, p.pose, p.K, p.K, p.w, p.h);
  const at::Tensor df = NumericalFeatureGradient(p.f2, r.uv);
  const at::Tensor j = DepthBasisJacobian(df, r.duv_ddepth, bases, weights);
  ASSERT_EQ(j.sizes(), (at::IntArrayRef{1, p.h, p.w, 2, n}));
  const at::Tensor mask = p.Interior(r).unsqueeze(-1).to(at::kDouble);
  const double eps = 1e-6;
  for (int i = 0; i < n; ++i) {
    at::Tensor e = at::zeros({1, n}, kDouble);
    e[0][i] = eps;
    const at::Tensor fd =
        (p.Residual(p.pose, DepthFromBasis(bases, weights + e)) -
         p.Residual(p.pose, DepthFromBasis(bases, weights - e))) /
        (2 * eps);
    const at::Tensor fd_l = fd.permute({0, 2, 3, 1}) * mask;
    const at::Tensor j_l = j.select(-1, i) * mask;
    EXPECT_LT(((j_l - fd_l).norm() / fd_l.norm()).item<double>(), 0.08)
        << "w" << i;
  }
}

TEST(DepthFromBasis, IsReluOfTheWeightedSum) {
  const at::Tensor bases =
      at::tensor({1.0, -1.0, 2.0, 0.5}, kDouble).view({1, 2, 1, 2});
  const at::Tensor w = at::tensor({1.0, -1.0}, kDouble).view({1, 2});
  const at::Tensor d = DepthFromBasis(bases, w);  // (1 - 2, -1 - 0.5) -> relu
  EXPECT_DOUBLE_EQ(d[0][0][0][0].item<double>(), 0.0);
  EXPECT_DOUBLE_EQ(d[0][0][0][1].item<double>(), 0.0);
  const at::Tensor d2 = DepthFromBasis(bases, -w);  // (1, 1.5)
  EXPECT_DOUBLE_EQ(d2[0][0][0][0].item<double>(), 1.0);
  EXPECT_DOUBLE_EQ(d2[0][0][0][1].item<double>(), 1.5);
  // Where the ReLU clips, dD/dw (and so dr/dw) is zero.
  const at::Tensor df = at::ones({1, 1, 2, 1, 2}, kDouble);
  const at::Tensor duv = at::ones({1, 1, 2, 2}, kDouble);
  EXPECT_EQ(DepthBasisJacobian(df, duv, bases, w).abs().sum().item<double>(),
            0.0);
  EXPECT_GT(DepthBasisJacobian(df, duv, bases, -w).abs().sum().item<double>(),
            0.0);
}

}  // namespace
}  // namespace regnet
