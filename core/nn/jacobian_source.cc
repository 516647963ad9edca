#include "core/nn/jacobian_source.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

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

namespace internal {

at::Tensor ChainPoseJacobianTensorOps(const at::Tensor& df2_duv,
                                      const at::Tensor& duv_ddelta,
                                      const at::Tensor& correction,
                                      double correction_scale) {
  // Eq. 5: dr/dT = -[df2/du df2/dv] [du/dT dv/dT]^T.
  // Broadcast multiply-add instead of a batched [C,2] x [2,6] matmul per pixel
  // (much faster on the CPU). The minus goes on the small d(u,v)/dT factor and
  // the sum is taken in place: the same floats as -(a b + c d), with one
  // full-size temporary instead of three.
  const at::Tensor d =
      -duv_ddelta.to(df2_duv.scalar_type()).unsqueeze(3);  // [B,H,W,1,2,6]
  at::Tensor j = df2_duv.select(-1, 0).unsqueeze(-1) * d.select(4, 0);
  j.add_(df2_duv.select(-1, 1).unsqueeze(-1) * d.select(4, 1));
  if (correction.defined()) {
    j = j.to(correction.scalar_type()).add_(correction_scale * correction);
  }
  return j;
}

}  // namespace internal

namespace {

bool NeedsGradient(const at::Tensor& t) {
  return t.requires_grad() && at::GradMode::is_enabled();
}

bool FusableOnCpu(const at::Tensor& t) {
  return t.is_cpu() && t.scalar_type() == at::kFloat && !NeedsGradient(t);
}

// ChainPoseJacobianTensorOps for CPU float tensors outside autograd, one pixel
// [b, h, w] at a time: j = (a_u * -d_u) + (a_v * -d_v) [+ scale * corr], each
// product and sum rounded to float in the tensor expression's order.
at::Tensor ChainPoseJacobianCpu(const at::Tensor& df2_duv,
                                const at::Tensor& duv_ddelta,
                                const at::Tensor& correction,
                                double correction_scale) {
  const int64_t b = df2_duv.size(0), h = df2_duv.size(1), w = df2_duv.size(2),
                c = df2_duv.size(3);
  const at::Tensor duv = duv_ddelta.to(at::kFloat).contiguous();
  at::Tensor j = at::empty({b, h, w, c, 6}, df2_duv.options());
  const float* a = df2_duv.data_ptr<float>();
  const auto as = df2_duv.strides();
  const float* corr =
      correction.defined() ? correction.data_ptr<float>() : nullptr;
  const at::IntArrayRef cs =
      correction.defined() ? correction.strides() : at::IntArrayRef();
  const float scale = static_cast<float>(correction_scale);
  const float* d = duv.data_ptr<float>();
  float* out = j.data_ptr<float>();
  at::parallel_for(0, b * h * w, 1, [&](int64_t begin, int64_t end) {
    for (int64_t p = begin; p < end; ++p) {
      const int64_t pb = p / (h * w), ph = p / w % h, pw = p % w;
      float du[6], dv[6];
      for (int k = 0; k < 6; ++k) {
        du[k] = -d[p * 12 + k];
        dv[k] = -d[p * 12 + 6 + k];
      }
      const float* ap = a + pb * as[0] + ph * as[1] + pw * as[2];
      float* op = out + p * c * 6;
      for (int64_t ch = 0; ch < c; ++ch) {
        const float au = ap[ch * as[3]], av = ap[ch * as[3] + as[4]];
        for (int k = 0; k < 6; ++k) op[ch * 6 + k] = au * du[k] + av * dv[k];
      }
      if (corr == nullptr) continue;
      const float* cp = corr + pb * cs[0] + ph * cs[1] + pw * cs[2];
      for (int64_t ch = 0; ch < c; ++ch) {
        for (int k = 0; k < 6; ++k)
          op[ch * 6 + k] += scale * cp[ch * cs[3] + k * cs[4]];
      }
    }
  });
  return j;
}

}  // namespace

at::Tensor ChainPoseJacobian(const at::Tensor& df2_duv,
                             const at::Tensor& duv_ddelta,
                             const at::Tensor& correction,
                             double correction_scale) {
  const bool fusable = FusableOnCpu(df2_duv) && duv_ddelta.is_cpu() &&
                       !NeedsGradient(duv_ddelta) &&
                       (!correction.defined() || FusableOnCpu(correction));
  if (!fusable) {
    return internal::ChainPoseJacobianTensorOps(df2_duv, duv_ddelta, correction,
                                                correction_scale);
  }
  return ChainPoseJacobianCpu(df2_duv, duv_ddelta, correction,
                              correction_scale);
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
