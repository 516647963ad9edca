#pragma once

// The Jacobian Prediction Network (paper Sec. 3.3, Fig. 3) and the
// JacobianSource that uses it at level 0. Internal LibTorch header of core.

#include <torch/nn.h>

#include <string>

#include "core/nn/jacobian_source.h"
#include "core/nn/network_config.h"

namespace regnet {

// x + conv(LeakyReLU(conv(x))), then LeakyReLU (a ResNet basic block without
// normalisation: batches are tiny).
class ResidualBlockImpl : public torch::nn::Module {
 public:
  explicit ResidualBlockImpl(int channels);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Conv2d conv1_{nullptr}, conv2_{nullptr};
};
TORCH_MODULE(ResidualBlock);

// concat(f1, bar f2, x, y) -> conv3x3 -> jpn_blocks residual blocks -> linear
// 1x1 conv (no final nonlinearity: entries of both signs). x, y are the
// pixel-centre coordinates normalised to [-1, 1]: the warp derivative d(u,v)/d
// delta depends on the pixel position (e.g. rotation about the optical axis
// moves pixels along
// (-y, x)), which a fully convolutional net otherwise has to infer from
// padding. Output channels: C x 6 (kLearnedPose, index c * 6 + j) or C x 2
// (kLearnedFeatureGradient, index c * 2 + {0: d/du, 1: d/dv}).
class JacobianNetworkImpl : public torch::nn::Module {
 public:
  explicit JacobianNetworkImpl(const NetworkConfig& config);

  // f1, f2_warped: [B, C0, H, W] (invalid pixels of f2_warped should be zero).
  // Returns [B, K, H, W] with K = C0 * 6 or C0 * 2 (see above).
  torch::Tensor forward(const torch::Tensor& f1,
                        const torch::Tensor& f2_warped);
  int entries_per_channel() const { return entries_; }

 private:
  int entries_;
  torch::nn::Conv2d input_{nullptr};
  std::vector<ResidualBlock> blocks_;
  torch::nn::Conv2d output_{nullptr};
};
TORCH_MODULE(JacobianNetwork);

// RegNet's Jacobian: the JPN's prediction at level 0 (mode kLearnedPose: the
// whole dr/d delta; kLearnedFeatureGradient: learned df2/d(u,v) chained with
// the analytic d(u,v)/d delta, Eq. 5), the numerical Jacobian (Eq. 5 + 7) at
// every other level (the paper: later levels are already in the convergence
// range).
class LearnedJacobian : public JacobianSource {
 public:
  // residual: add the prediction to the numerical Jacobian (kLearnedPose) or to
  // the numerical feature gradient (kLearnedFeatureGradient); see
  // NetworkConfig.
  LearnedJacobian(JacobianNetwork network, JacobianMode mode, bool residual,
                  int learned_level = 0);
  std::string Name() const override { return "learned"; }
  at::Tensor PoseJacobian(const WarpState& state) override;

 private:
  JacobianNetwork network_;
  JacobianMode mode_;
  bool residual_;
  int learned_level_;
  NumericalJacobian numerical_;
};

}  // namespace regnet
