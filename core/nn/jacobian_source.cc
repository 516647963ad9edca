#include "core/nn/jacobian_source.h"

#include <ATen/ATen.h>

#include "core/nn/torch_geometry.h"
#include "core/util/check.h"

namespace regnet {

at::Tensor NumericalFeatureGradient(const at::Tensor& f2,
                                    const at::Tensor& uv) {
  REGNET_CHECK(uv.dim() == 4 && uv.size(3) == 2)
      << "NumericalFeatureGradient expects uv [B,H,W,2], got " << uv.sizes();
  const int64_t w = uv.size(2);
  const at::Tensor ex =
      at::tensor({1.0, 0.0}, at::TensorOptions().dtype(at::kDouble))
          .to(uv.options());
  const at::Tensor ey =
      at::tensor({0.0, 1.0}, at::TensorOptions().dtype(at::kDouble))
          .to(uv.options());
  // The four taps of Eq. 7 in one grid_sample call, side by side along width.
  const at::Tensor taps = at::cat({uv + ex, uv - ex, uv + ey, uv - ey}, 2);
  const at::Tensor s =
      tg::SampleBilinear(f2, taps, /*border=*/true);  // [B,C,H,4W]
  const at::Tensor du = (s.narrow(3, 0, w) - s.narrow(3, w, w)) * 0.5;
  const at::Tensor dv = (s.narrow(3, 2 * w, w) - s.narrow(3, 3 * w, w)) * 0.5;
  return at::stack({du, dv}, -1).permute({0, 2, 3, 1, 4});  // [B,H,W,C,2]
}

at::Tensor FeaturesWithCentralDifferences(const at::Tensor& f2) {
  REGNET_CHECK(f2.dim() == 4)
      << "FeaturesWithCentralDifferences expects [B,C,H,W], got " << f2.sizes();
  const int64_t h = f2.size(2), w = f2.size(3);
  const at::Tensor p = at::replication_pad2d(f2, {1, 1, 1, 1});
  const at::Tensor gu =
      (p.narrow(2, 1, h).narrow(3, 2, w) - p.narrow(2, 1, h).narrow(3, 0, w)) *
      0.5;
  const at::Tensor gv =
      (p.narrow(2, 2, h).narrow(3, 1, w) - p.narrow(2, 0, h).narrow(3, 1, w)) *
      0.5;
  return at::cat({f2, gu, gv}, 1);
}

at::Tensor ChainPoseJacobian(const at::Tensor& df2_duv,
                             const at::Tensor& duv_ddelta) {
  // Eq. 5: dr/dT = -[df2/du df2/dv] [du/dT dv/dT]^T.
  // Broadcast multiply-add instead of a batched [C,2] x [2,6] matmul per pixel
  // (much faster on the CPU). The minus goes on the small d(u,v)/dT factor and
  // the sum is taken in place: the same floats as -(a b + c d), with one
  // full-size temporary instead of three.
  const at::Tensor d =
      -duv_ddelta.to(df2_duv.scalar_type()).unsqueeze(3);  // [B,H,W,1,2,6]
  at::Tensor j = df2_duv.select(-1, 0).unsqueeze(-1) * d.select(4, 0);
  j.add_(df2_duv.select(-1, 1).unsqueeze(-1) * d.select(4, 1));
  return j;
}

at::Tensor DepthFromBasis(const at::Tensor& bases, const at::Tensor& weights) {
  REGNET_CHECK(bases.dim() == 4 && weights.dim() == 2 &&
               bases.size(0) == weights.size(0) &&
               bases.size(1) == weights.size(1))
      << "DepthFromBasis expects bases [B,N,H,W] and weights [B,N], got "
      << bases.sizes() << " and " << weights.sizes();
  return at::relu((bases * weights.unsqueeze(-1).unsqueeze(-1)).sum(1, true));
}

at::Tensor DepthBasisJacobian(const at::Tensor& df2_duv,
                              const at::Tensor& duv_ddepth,
                              const at::Tensor& bases,
                              const at::Tensor& weights) {
  // Eq. 6: dr/dw = -df2/d(u,v) d(u,v)/dD dD/dw, dD/dw = B where w^T B > 0.
  const at::Tensor dd =
      duv_ddepth.to(df2_duv.scalar_type()).unsqueeze(3);   // [B,H,W,1,2]
  const at::Tensor dr_dd = -(df2_duv * dd).sum(-1, true);  // [B,H,W,C,1]
  const at::Tensor pre =
      (bases * weights.unsqueeze(-1).unsqueeze(-1)).sum(1, true);
  const at::Tensor dd_dw =
      bases * (pre > 0).to(bases.scalar_type());            // [B,N,H,W]
  return dr_dd * dd_dw.permute({0, 2, 3, 1}).unsqueeze(3);  // [B,H,W,C,N]
}

at::Tensor NumericalJacobian::PoseJacobian(const WarpState& state) {
  return ChainPoseJacobian(NumericalFeatureGradient(state.f2, state.uv),
                           state.duv_ddelta);
}

}  // namespace regnet
