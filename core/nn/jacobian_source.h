#pragma once

// Internal (LibTorch) header: where the LM solver gets dr/d delta from. The
// numerical Jacobian of the paper (Eq. 5 with Eq. 7) is implemented here; the
// learned Jacobian (JPN, Sec. 3.3) implements the same interface elsewhere.
//
// Residual (paper Eq. 1): r = f1 - f2(tau(x, T, D)), per pixel and channel.
// Jacobians are d r / d delta for the left perturbation T <- exp(delta) * T,
// delta = (rho, phi) translation first.

#include <ATen/core/Tensor.h>

#include <string>

namespace regnet {

// Everything a Jacobian source may look at, for one pyramid level at the
// current pose. Shapes: B batch, C channels, H x W the level's v0 grid, Ht x Wt
// its v1 (target) grid.
struct WarpState {
  int level = 0;          // pyramid level, 0 = coarsest
  at::Tensor f1;          // [B,C,H,W] source features (v0)
  at::Tensor f2;          // [B,C,Ht,Wt] target features (v1), unwarped
  at::Tensor f2_warped;   // [B,C,H,W] f2 sampled at uv (the paper's bar f2)
  at::Tensor valid;       // [B,1,H,W] bool: the residual of the pixel counts
  at::Tensor uv;          // [B,H,W,2] tau(x, T, D) in v1's continuous coords
  at::Tensor duv_ddelta;  // [B,H,W,2,6] analytic d(u,v)/d delta
  at::Tensor duv_ddepth;  // [B,H,W,2] analytic d(u,v)/dD
  at::Tensor depth;       // [B,1,H,W] the depth used for the warp
  at::Tensor K0;          // [B,3,3] v0 intrinsics at this level
  at::Tensor K1;          // [B,3,3] v1 intrinsics at this level
  at::Tensor cam1_from_cam0;  // [B,4,4] the current pose
};

class JacobianSource {
 public:
  virtual ~JacobianSource() = default;
  virtual std::string Name() const = 0;
  // d r / d delta, [B,H,W,C,6]. Rows of invalid pixels are ignored by the
  // solver (they may hold anything finite). In the solver's differentiable mode
  // the result may carry autograd history; in inference mode it is called under
  // no-grad.
  virtual at::Tensor PoseJacobian(const WarpState& state) = 0;
};

// Eq. 7: central differences of f2 at the warped location, df2/du =
// (f2(u+1, v) - f2(u-1, v)) / 2, df2/dv likewise, sampled bilinearly (border
// padding for the +-1 taps). Returns [B,H,W,C,2] (last dim: d/du, d/dv).
// Differentiable in f2 and uv.
at::Tensor NumericalFeatureGradient(const at::Tensor& f2, const at::Tensor& uv);

// f2 stacked with its Eq. 7 central differences at the pixel centres:
// [B,3C,Ht,Wt] = (f2, df2/du, df2/dv), the border replicated. Because bilinear
// interpolation commutes with whole-pixel shifts, sampling this at uv gives
// f2(uv) and, wherever 1.5 <= u < Wt - 1.5 and 1.5 <= v < Ht - 1.5, exactly
// NumericalFeatureGradient(f2, uv), in one grid_sample (the solver's fast
// path).
at::Tensor FeaturesWithCentralDifferences(const at::Tensor& f2);

// Eq. 5: dr/d delta = -df2/d(u,v) * d(u,v)/d delta.
// df2_duv [B,H,W,C,2], duv_ddelta [B,H,W,2,6] -> [B,H,W,C,6]; with a
// `correction` [B,H,W,C,6], plus correction_scale * correction (the learned
// residual). CPU float tensors outside autograd take one pass that writes the
// result once; every other input the tensor expression. Both give the same
// floats: each lane -(a d_u) ... is rounded in the same order.
at::Tensor ChainPoseJacobian(const at::Tensor& df2_duv,
                             const at::Tensor& duv_ddelta,
                             const at::Tensor& correction = at::Tensor(),
                             double correction_scale = 0.0);

namespace internal {
// ChainPoseJacobian through the tensor expression, whatever the input (for
// tests of the one-pass path).
at::Tensor ChainPoseJacobianTensorOps(const at::Tensor& df2_duv,
                                      const at::Tensor& duv_ddelta,
                                      const at::Tensor& correction,
                                      double correction_scale);
}  // namespace internal

// Eq. 6 for D = ReLU(w^T B): dr/dw = -df2/d(u,v) * d(u,v)/dD * dD/dw with
// dD/dw_n = B_n where w^T B > 0, else 0.
// df2_duv [B,H,W,C,2], duv_ddepth [B,H,W,2], bases [B,N,H,W], weights [B,N]
// -> [B,H,W,C,N].
at::Tensor DepthBasisJacobian(const at::Tensor& df2_duv,
                              const at::Tensor& duv_ddepth,
                              const at::Tensor& bases,
                              const at::Tensor& weights);

// D = ReLU(w^T B): bases [B,N,H,W], weights [B,N] -> [B,1,H,W].
at::Tensor DepthFromBasis(const at::Tensor& bases, const at::Tensor& weights);

// The numerical Jacobian (Eq. 5 + Eq. 7): ChainPoseJacobian(
// NumericalFeatureGradient(f2, uv), duv_ddelta).
class NumericalJacobian : public JacobianSource {
 public:
  std::string Name() const override { return "numerical"; }
  at::Tensor PoseJacobian(const WarpState& state) override;
};

}  // namespace regnet
