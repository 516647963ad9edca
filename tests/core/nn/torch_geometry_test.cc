#include "core/nn/torch_geometry.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include <random>

#include "core/geometry/se3.h"
#include "core/geometry/warp.h"

namespace regnet {
namespace {

const at::TensorOptions kDouble = at::TensorOptions().dtype(at::kDouble);

PinholeCamera Cam(double skew = 0.0) {
  PinholeCamera c;
  c.fx = 20.0;
  c.fy = 18.0;
  c.cx = 8.2;
  c.cy = 6.1;
  c.skew = skew;
  return c;
}

Rigid3d Motion() {
  Vector6d d;
  d << 0.1, -0.05, 0.2, 0.03, -0.08, 0.05;
  return SE3Exp(d);
}

at::Tensor Grad(const at::Tensor& y, const at::Tensor& x) {
  return torch::autograd::grad({y}, {x}, {}, /*retain_graph=*/true)[0];
}

TEST(TorchGeometry, SE3ExpMatchesHost) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vector6d> ds(6);
  for (auto& d : ds)
    for (int i = 0; i < 6; ++i) d(i) = u(rng);
  ds[0].setZero();
  ds[1] = ds[1] * 1e-5;
  at::Tensor t = at::empty({6, 6}, kDouble);
  for (int b = 0; b < 6; ++b)
    for (int i = 0; i < 6; ++i) t[b][i] = ds[b](i);
  const std::vector<Rigid3d> poses = tg::TensorToPoses(tg::SE3Exp(t));
  for (int b = 0; b < 6; ++b) {
    EXPECT_LT((poses[b].ToMatrix() - SE3Exp(ds[b]).ToMatrix()).norm(), 1e-12)
        << b;
  }
  // Float follows the same path.
  const std::vector<Rigid3d> pf =
      tg::TensorToPoses(tg::SE3Exp(t.to(at::kFloat)));
  for (int b = 0; b < 6; ++b)
    EXPECT_LT((pf[b].ToMatrix() - SE3Exp(ds[b]).ToMatrix()).norm(), 1e-5) << b;
}

TEST(TorchGeometry, SE3ExpGradientIsFiniteAtZeroAndMatchesFiniteDifferences) {
  for (double scale : {0.0, 0.7}) {
    at::Tensor d = (at::rand({1, 6}, kDouble) * scale).requires_grad_(true);
    const at::Tensor w = at::rand({1, 4, 4}, kDouble);
    const at::Tensor y = (tg::SE3Exp(d) * w).sum();
    const at::Tensor g = Grad(y, d);
    ASSERT_TRUE(at::isfinite(g).all().item<bool>());
    for (int i = 0; i < 6; ++i) {
      const double eps = 1e-6;
      at::Tensor e = at::zeros({1, 6}, kDouble);
      e[0][i] = eps;
      const double fd =
          ((tg::SE3Exp(d.detach() + e) * w).sum().item<double>() -
           (tg::SE3Exp(d.detach() - e) * w).sum().item<double>()) /
          (2 * eps);
      EXPECT_NEAR(fd, g[0][i].item<double>(), 1e-7)
          << "scale " << scale << " i " << i;
    }
  }
}

TEST(TorchGeometry, PosesAndCamerasRoundTrip) {
  const Rigid3d t = Motion();
  const at::Tensor p = tg::PosesToTensor({t, Rigid3d()}, kDouble);
  EXPECT_EQ(p.sizes(), (at::IntArrayRef{2, 4, 4}));
  EXPECT_LT((tg::TensorToPoses(p)[0].ToMatrix() - t.ToMatrix()).norm(), 1e-15);
  const at::Tensor k =
      tg::ScaleIntrinsics(tg::CamerasToTensor({Cam(0.4)}, kDouble), 0.5, 0.25);
  const Eigen::Matrix3d ref = Cam(0.4).Scaled(0.5, 0.25).K();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(k[0][i][j].item<double>(), ref(i, j), 1e-12);
  const at::Tensor pts = at::rand({2, 5, 3}, kDouble);
  const at::Tensor moved = tg::TransformPoints(p, pts);
  const Eigen::Vector3d x(pts[0][3][0].item<double>(),
                          pts[0][3][1].item<double>(),
                          pts[0][3][2].item<double>());
  const Eigen::Vector3d tx = t * x;
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(moved[0][3][i].item<double>(), tx(i), 1e-12);
}

TEST(TorchGeometry, WarpDepthMapMatchesHost) {
  const int h = 9, w = 13;
  const PinholeCamera cam0 = Cam(0.5), cam1 = Cam(0.2).Scaled(1.1, 0.9);
  const Rigid3d t = Motion();
  at::Tensor depth = 1.0 + at::rand({1, 1, h, w}, kDouble) * 2.0;
  depth[0][0][2][3] = 0.0;   // invalid depth
  depth[0][0][4][4] = -1.0;  // invalid too
  const tg::WarpResult r =
      tg::WarpDepthMap(depth, tg::PosesToTensor({t}, kDouble),
                       tg::CamerasToTensor({cam0}, kDouble),
                       tg::CamerasToTensor({cam1}, kDouble), w, h);
  int num_valid = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double d = depth[0][0][y][x].item<double>();
      const WarpPoint p = WarpPixel({x + 0.5, y + 0.5}, d, t, cam0, cam1);
      const bool valid = p.valid && BilinearInside(p.uv.x(), p.uv.y(), w, h);
      ASSERT_EQ(r.in_front[0][0][y][x].item<bool>(), p.valid) << x << "," << y;
      ASSERT_EQ(r.valid[0][0][y][x].item<bool>(), valid) << x << "," << y;
      num_valid += valid;
      if (!p.valid) continue;
      EXPECT_NEAR(r.uv[0][y][x][0].item<double>(), p.uv.x(), 1e-10);
      EXPECT_NEAR(r.uv[0][y][x][1].item<double>(), p.uv.y(), 1e-10);
      for (int k = 0; k < 2; ++k) {
        EXPECT_NEAR(r.duv_ddepth[0][y][x][k].item<double>(), p.duv_ddepth(k),
                    1e-10);
        for (int j = 0; j < 6; ++j)
          EXPECT_NEAR(r.duv_ddelta[0][y][x][k][j].item<double>(),
                      p.duv_ddelta(k, j), 1e-9);
      }
    }
  }
  EXPECT_GT(num_valid, h * w / 3);
  EXPECT_LT(num_valid, h * w);
  EXPECT_TRUE(at::isfinite(r.uv).all().item<bool>());
}

TEST(TorchGeometry, WarpDerivativesMatchAutograd) {
  const int h = 6, w = 7;
  const at::Tensor depth =
      (1.0 + at::rand({2, 1, h, w}, kDouble)).requires_grad_(true);
  const at::Tensor pose = tg::PosesToTensor({Motion(), Rigid3d()}, kDouble);
  const at::Tensor k = tg::CamerasToTensor({Cam(0.3), Cam()}, kDouble);
  const at::Tensor delta = at::zeros({2, 6}, kDouble).requires_grad_(true);
  const tg::WarpResult r =
      tg::WarpDepthMap(depth, tg::PerturbLeft(delta, pose), k, k, w, h);
  const at::Tensor weights = at::randn({2, h, w, 2}, kDouble);
  const at::Tensor y = (r.uv * weights).sum();
  const at::Tensor g_delta = Grad(y, delta);  // [2,6]
  const at::Tensor g_depth = Grad(y, depth);  // [2,1,h,w]
  const at::Tensor ref_delta =
      (r.duv_ddelta * weights.unsqueeze(-1)).sum({1, 2, 3});
  const at::Tensor ref_depth = (r.duv_ddepth * weights).sum(-1).unsqueeze(1);
  EXPECT_LT((g_delta - ref_delta).abs().max().item<double>(), 1e-9);
  EXPECT_LT((g_depth - ref_depth).abs().max().item<double>(), 1e-9);
}

TEST(TorchGeometry, SampleBilinearMatchesHostWithMasks) {
  const int h = 5, w = 6, c = 2;
  ImageF img(w, h, c);
  at::Tensor f = at::empty({1, c, h, w}, kDouble);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < c; ++k) {
        const float v = static_cast<float>(u01(rng));
        img.at(x, y, k) = v;
        f[0][k][y][x] = v;
      }
  const int n = 40;
  at::Tensor uv = at::empty({1, 1, n, 2}, kDouble);
  std::uniform_real_distribution<double> uu(-0.5, w + 0.5), uvv(-0.5, h + 0.5);
  for (int i = 0; i < n; ++i) {
    uv[0][0][i][0] = uu(rng);
    uv[0][0][i][1] = uvv(rng);
  }
  uv[0][0][0][0] = 0.5;  // exact pixel centres on the border
  uv[0][0][0][1] = 0.5;
  uv[0][0][1][0] = w - 0.5;
  const at::Tensor s = tg::SampleBilinear(f, uv);
  const at::Tensor inside = tg::InsideMask(uv, w, h);
  int num_inside = 0;
  for (int i = 0; i < n; ++i) {
    const double a = uv[0][0][i][0].item<double>(),
                 b = uv[0][0][i][1].item<double>();
    float ref[2];
    const bool ok = SampleBilinear(img, a, b, ref);
    ASSERT_EQ(inside[0][0][0][i].item<bool>(), ok) << a << "," << b;
    num_inside += ok;
    if (!ok) continue;
    for (int k = 0; k < c; ++k)
      EXPECT_NEAR(s[0][k][0][i].item<double>(), ref[k], 1e-6);
  }
  EXPECT_GT(num_inside, 10);
}

TEST(TorchGeometry, PixelGridIsCentred) {
  const at::Tensor g = tg::PixelGrid(2, 3, kDouble);
  EXPECT_DOUBLE_EQ(g[1][2][0].item<double>(), 2.5);
  EXPECT_DOUBLE_EQ(g[1][2][1].item<double>(), 1.5);
}

}  // namespace
}  // namespace regnet
