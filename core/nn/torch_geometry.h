#pragma once

// Internal (LibTorch) header of regnet_nn: batched SE(3), warping and
// sampling. Used by the LM solver, the networks, training and tests. Not for
// other modules' public headers. All functions are device- and dtype-agnostic
// (they follow their inputs) and differentiable with autograd unless noted.
//
// Shapes: B batch, H x W a source (v0) grid, C channels.
//   pose (cam1_from_cam0)  [B,4,4]   homogeneous, last row (0,0,0,1)
//   intrinsics K           [B,3,3]   [fx skew cx; 0 fy cy; 0 0 1] at the grid's
//   scale depth                  [B,1,H,W] camera z of v0, 0 = invalid uv
//   [B,H,W,2] continuous (u, v) in v1 (core/camera.h)

#include <ATen/core/Tensor.h>

#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"

namespace regnet {
namespace tg {

// ---- host <-> tensor ----
// [B,4,4] from host poses, with the device and dtype of `options`.
at::Tensor PosesToTensor(const std::vector<Rigid3d>& poses,
                         const at::TensorOptions& options);
std::vector<Rigid3d> TensorToPoses(const at::Tensor& poses);  // [B,4,4]
// [B,3,3] from cameras (already scaled to the grid they are used with).
at::Tensor CamerasToTensor(const std::vector<PinholeCamera>& cameras,
                           const at::TensorOptions& options);
// K of a [B,3,3] batch scaled by (sx, sy), like PinholeCamera::Scaled.
at::Tensor ScaleIntrinsics(const at::Tensor& K, double sx, double sy);

// ---- SE(3) ----
// exp of twists delta [B,6] = (rho, phi) -> [B,4,4]. Differentiable everywhere,
// including delta = 0 (Taylor branches without NaN gradients).
at::Tensor SE3Exp(const at::Tensor& delta);
// Left update exp(delta) * T (the solver's update).
at::Tensor PerturbLeft(const at::Tensor& delta, const at::Tensor& pose);
// Applies [B,4,4] poses to points [B,...,3] -> [B,...,3].
at::Tensor TransformPoints(const at::Tensor& pose, const at::Tensor& points);

// ---- warp tau(x, T, D) of a whole depth map ----
struct WarpOptions {
  // A warped point counts only with camera z above this (in depth units).
  double min_z = 1e-6;
  // Compute duv_ddelta / duv_ddepth (skipped for cost-only evaluation).
  bool derivatives = true;
};

struct WarpResult {
  at::Tensor uv;        // [B,H,W,2] warped coordinates, also outside the
                        // target (0 where not in_front)
  at::Tensor point;     // [B,H,W,3] T * X in cam1
  at::Tensor in_front;  // [B,1,H,W] bool: depth > 0 and z > min_z
  at::Tensor valid;     // [B,1,H,W] bool: in_front and the bilinear taps
                        // inside the target width1 x height1 (InsideMask)
  at::Tensor
      duv_ddelta;  // [B,H,W,2,6] analytic d(u,v)/d delta (Eq. 5), 0 where
                   // not in_front; undefined without options.derivatives
  at::Tensor duv_ddepth;  // [B,H,W,2] analytic d(u,v)/dD (Eq. 6), likewise
};

// The continuous pixel-centre grid of an H x W image: [H,W,2] with (x+0.5,
// y+0.5).
at::Tensor PixelGrid(int height, int width, const at::TensorOptions& options);

// Warps every pixel of v0's depth map into a width1 x height1 target.
WarpResult WarpDepthMap(const at::Tensor& depth, const at::Tensor& pose,
                        const at::Tensor& K0, const at::Tensor& K1, int width1,
                        int height1,
                        const WarpOptions& options = WarpOptions());

// ---- bilinear sampling ----
// [B,1,Hs,Ws] bool: uv [B,Hs,Ws,2] lies between the outermost pixel centres of
// a width x height image, 0.5 <= u <= width - 0.5 (every tap of non-zero weight
// inside; same rule as BilinearInside in core/warp.h).
at::Tensor InsideMask(const at::Tensor& uv, int width, int height);
// Samples features [B,C,H,W] at uv [B,Hs,Ws,2] -> [B,C,Hs,Ws] with grid_sample
// (bilinear, align_corners = false, grid = 2 u / W - 1). `border` selects
// padding_mode border instead of zeros (the numerical Jacobian's u +- 1 taps).
// Differentiable in features and uv.
at::Tensor SampleBilinear(const at::Tensor& features, const at::Tensor& uv,
                          bool border = false);

}  // namespace tg
}  // namespace regnet
