#include "core/nn/torch_geometry.h"

#include <ATen/ATen.h>

#include "core/util/check.h"

namespace regnet {
namespace tg {

at::Tensor PosesToTensor(const std::vector<Rigid3d>& poses,
                         const at::TensorOptions& options) {
  at::Tensor t = at::empty({static_cast<int64_t>(poses.size()), 4, 4},
                           at::TensorOptions().dtype(at::kDouble));
  auto a = t.accessor<double, 3>();
  for (size_t b = 0; b < poses.size(); ++b) {
    const Eigen::Matrix4d m = poses[b].ToMatrix();
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) a[b][i][j] = m(i, j);
  }
  return t.to(options);
}

std::vector<Rigid3d> TensorToPoses(const at::Tensor& poses) {
  REGNET_CHECK(poses.dim() == 3 && poses.size(1) == 4 && poses.size(2) == 4)
      << "TensorToPoses expects [B,4,4], got " << poses.sizes();
  const at::Tensor t = poses.detach().to(at::kCPU, at::kDouble).contiguous();
  auto a = t.accessor<double, 3>();
  std::vector<Rigid3d> out(t.size(0));
  for (int64_t b = 0; b < t.size(0); ++b) {
    Eigen::Matrix4d m;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) m(i, j) = a[b][i][j];
    out[b] = Rigid3d::FromMatrix(m);
  }
  return out;
}

at::Tensor CamerasToTensor(const std::vector<PinholeCamera>& cameras,
                           const at::TensorOptions& options) {
  at::Tensor t = at::empty({static_cast<int64_t>(cameras.size()), 3, 3},
                           at::TensorOptions().dtype(at::kDouble));
  auto a = t.accessor<double, 3>();
  for (size_t b = 0; b < cameras.size(); ++b) {
    const Eigen::Matrix3d k = cameras[b].K();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) a[b][i][j] = k(i, j);
  }
  return t.to(options);
}

at::Tensor ScaleIntrinsics(const at::Tensor& K, double sx, double sy) {
  const at::Tensor s =
      at::tensor({sx, sy, 1.0}, at::TensorOptions().dtype(at::kDouble))
          .to(K.options())
          .view({1, 3, 1});
  return K * s;  // rows (fx skew cx) * sx, (0 fy cy) * sy
}

namespace {

// [...,3] -> [...,3,3] skew-symmetric matrices.
at::Tensor HatT(const at::Tensor& w) {
  const at::Tensor x = w.select(-1, 0), y = w.select(-1, 1),
                   z = w.select(-1, 2);
  const at::Tensor o = at::zeros_like(x);
  std::vector<int64_t> shape(w.sizes().begin(), w.sizes().end() - 1);
  shape.push_back(3);
  shape.push_back(3);
  return at::stack({o, -z, y, z, o, -x, -y, x, o}, -1).view(shape);
}

at::Tensor Where(const at::Tensor& c, const at::Tensor& a,
                 const at::Tensor& b) {
  return at::where(c, a, b);
}

}  // namespace

at::Tensor SE3Exp(const at::Tensor& delta) {
  REGNET_CHECK(delta.dim() == 2 && delta.size(1) == 6)
      << "SE3Exp expects [B,6], got " << delta.sizes();
  const at::Tensor rho = delta.narrow(1, 0, 3);
  const at::Tensor phi = delta.narrow(1, 3, 3);
  const at::Tensor t2 = (phi * phi).sum(1, true).unsqueeze(-1);  // [B,1,1]
  // Series below the threshold; theta_safe keeps the unused closed-form branch
  // finite so that where() has no NaN gradient at phi = 0.
  const double threshold = delta.scalar_type() == at::kDouble ? 1e-6 : 1e-2;
  const at::Tensor small = t2 < threshold;
  const at::Tensor ts = at::sqrt(Where(small, at::ones_like(t2), t2));
  const at::Tensor t4 = t2 * t2;
  const at::Tensor a =
      Where(small, 1.0 - t2 / 6.0 + t4 / 120.0, at::sin(ts) / ts);
  const at::Tensor b = Where(small, 0.5 - t2 / 24.0 + t4 / 720.0,
                             (1.0 - at::cos(ts)) / (ts * ts));
  const at::Tensor c = Where(small, 1.0 / 6.0 - t2 / 120.0 + t4 / 5040.0,
                             (ts - at::sin(ts)) / (ts * ts * ts));
  const at::Tensor w = HatT(phi);
  const at::Tensor w2 = at::matmul(w, w);
  const at::Tensor eye = at::eye(3, delta.options()).unsqueeze(0);
  const at::Tensor r = eye + a * w + b * w2;
  const at::Tensor v = eye + b * w + c * w2;
  const at::Tensor t = at::matmul(v, rho.unsqueeze(-1));  // [B,3,1]
  const at::Tensor top = at::cat({r, t}, 2);              // [B,3,4]
  const at::Tensor bottom =
      at::tensor({0.0, 0.0, 0.0, 1.0}, at::TensorOptions().dtype(at::kDouble))
          .to(delta.options())
          .view({1, 1, 4})
          .expand({delta.size(0), 1, 4});
  return at::cat({top, bottom}, 1);
}

at::Tensor PerturbLeft(const at::Tensor& delta, const at::Tensor& pose) {
  return at::matmul(SE3Exp(delta), pose);
}

at::Tensor TransformPoints(const at::Tensor& pose, const at::Tensor& points) {
  const int64_t batch = points.size(0);
  const at::Tensor p = points.reshape({batch, -1, 3});
  const at::Tensor r = pose.narrow(1, 0, 3).narrow(2, 0, 3);  // [B,3,3]
  const at::Tensor t = pose.narrow(1, 0, 3).select(2, 3);     // [B,3]
  return (at::matmul(p, r.transpose(1, 2)) + t.unsqueeze(1))
      .view(points.sizes());
}

at::Tensor PixelGrid(int height, int width, const at::TensorOptions& options) {
  const at::Tensor xs = at::arange(width, options) + 0.5;
  const at::Tensor ys = at::arange(height, options) + 0.5;
  const auto mesh = at::meshgrid({ys, xs}, "ij");
  return at::stack({mesh[1], mesh[0]}, -1);  // (u, v)
}

at::Tensor InsideMask(const at::Tensor& uv, int width, int height) {
  const at::Tensor u = uv.select(-1, 0), v = uv.select(-1, 1);
  return ((u >= 0.5) & (u <= width - 0.5) & (v >= 0.5) & (v <= height - 0.5))
      .unsqueeze(1);
}

WarpResult WarpDepthMap(const at::Tensor& depth, const at::Tensor& pose,
                        const at::Tensor& K0, const at::Tensor& K1, int width1,
                        int height1, const WarpOptions& options) {
  REGNET_CHECK(depth.dim() == 4 && depth.size(1) == 1)
      << "WarpDepthMap expects depth [B,1,H,W], got " << depth.sizes();
  const int64_t batch = depth.size(0), h = depth.size(2), w = depth.size(3);
  REGNET_CHECK(pose.dim() == 3 && pose.size(0) == batch &&
               K0.size(0) == batch && K1.size(0) == batch)
      << "WarpDepthMap: pose " << pose.sizes() << ", K0 " << K0.sizes()
      << ", K1 " << K1.sizes() << " do not match depth " << depth.sizes();
  const at::TensorOptions opts = depth.options();
  const at::Tensor grid = PixelGrid(h, w, opts).view({1, h * w, 2});
  const at::Tensor homog =
      at::cat({grid, at::ones({1, h * w, 1}, opts)}, 2);  // [1,HW,3]
  const at::Tensor ray =
      at::matmul(homog, at::linalg_inv(K0).transpose(1, 2));  // [B,HW,3]
  const at::Tensor d = depth.reshape({batch, h * w, 1});
  const at::Tensor r = pose.narrow(1, 0, 3).narrow(2, 0, 3);
  const at::Tensor t = pose.narrow(1, 0, 3).select(2, 3);
  const at::Tensor p = at::matmul(ray * d, r.transpose(1, 2)) + t.unsqueeze(1);
  const at::Tensor px = p.select(2, 0), py = p.select(2, 1),
                   pz = p.select(2, 2);
  const at::Tensor in_front =
      (pz > options.min_z) & (d.squeeze(2) > 0);  // [B,HW]
  const at::Tensor iz = 1.0 / at::where(in_front, pz, at::ones_like(pz));
  auto k = [&](int i, int j) {
    return K1.select(1, i).select(1, j).unsqueeze(1);
  };
  const at::Tensor fx = k(0, 0), skew = k(0, 1), cx = k(0, 2), fy = k(1, 1),
                   cy = k(1, 2);
  const at::Tensor xn = px * iz, yn = py * iz;
  const at::Tensor zero = at::zeros_like(xn);
  const at::Tensor u = at::where(in_front, fx * xn + skew * yn + cx, zero);
  const at::Tensor v = at::where(in_front, fy * yn + cy, zero);

  WarpResult out;
  out.uv = at::stack({u, v}, -1).view({batch, h, w, 2});
  out.point = p.view({batch, h, w, 3});
  out.in_front = in_front.view({batch, 1, h, w});
  out.valid = out.in_front & InsideMask(out.uv, width1, height1);
  if (!options.derivatives) return out;

  // d(u,v)/dp, [B,HW,2,3]; zero where not in front.
  const at::Tensor mask = in_front.to(opts.dtype());
  const at::Tensor iz2 = iz * iz;
  const at::Tensor du =
      at::stack({fx * iz, skew * iz, -(fx * px + skew * py) * iz2}, -1);
  const at::Tensor dv = at::stack({zero, fy * iz, -fy * py * iz2}, -1);
  const at::Tensor duv_dp =
      at::stack({du, dv}, 2) * mask.unsqueeze(-1).unsqueeze(-1);
  // dp/d delta = [I | -[p]x] (left perturbation, Eq. 5's analytic factor).
  // Row a of d(u,v)/dp times -[p]x is p x a; written out elementwise because
  // batched 3x3 matmuls over every pixel are slow on the CPU.
  const at::Tensor a0 = duv_dp.select(3, 0), a1 = duv_dp.select(3, 1),
                   a2 = duv_dp.select(3, 2);  // [B,HW,2]
  const at::Tensor qx = px.unsqueeze(2), qy = py.unsqueeze(2),
                   qz = pz.unsqueeze(2);
  const at::Tensor d_rot =
      at::stack({qy * a2 - qz * a1, qz * a0 - qx * a2, qx * a1 - qy * a0}, 3);
  out.duv_ddelta = at::cat({duv_dp, d_rot}, 3).view({batch, h, w, 2, 6});
  // dp/dD = R * ray.
  const at::Tensor rray = at::matmul(ray, r.transpose(1, 2));  // [B,HW,3]
  out.duv_ddepth = (duv_dp * rray.unsqueeze(2)).sum(-1).view({batch, h, w, 2});
  return out;
}

at::Tensor SampleBilinear(const at::Tensor& features, const at::Tensor& uv,
                          bool border) {
  REGNET_CHECK(features.dim() == 4 && uv.dim() == 4 && uv.size(3) == 2 &&
               features.size(0) == uv.size(0))
      << "SampleBilinear expects features [B,C,H,W] and uv [B,Hs,Ws,2], got "
      << features.sizes() << " and " << uv.sizes();
  const double w = static_cast<double>(features.size(3));
  const double h = static_cast<double>(features.size(2));
  // align_corners = false: pixel i's centre (u = i + 0.5) is at 2 u / W - 1.
  const at::Tensor grid = at::stack(
      {uv.select(-1, 0) * (2.0 / w) - 1.0, uv.select(-1, 1) * (2.0 / h) - 1.0},
      -1);
  return at::grid_sampler(features, grid.to(features.scalar_type()),
                          /*interpolation_mode=*/0,
                          /*padding_mode=*/border ? 1 : 0,
                          /*align_corners=*/false);
}

}  // namespace tg
}  // namespace regnet
