#include "core/nn/jacobian_network.h"

#include "core/nn/conv_layer.h"
#include "core/util/check.h"

namespace regnet {
namespace {

namespace F = torch::nn::functional;

const auto kAct = F::LeakyReLUFuncOptions().negative_slope(0.1);

}  // namespace

ResidualBlockImpl::ResidualBlockImpl(int channels) {
  conv1_ = register_module("conv1", ReplicateConv(channels, channels, 3));
  conv2_ = register_module("conv2", ReplicateConv(channels, channels, 3));
}

torch::Tensor ResidualBlockImpl::forward(const torch::Tensor& x) {
  return F::leaky_relu(
      x + ForwardConv(conv2_, F::leaky_relu(ForwardConv(conv1_, x), kAct)),
      kAct);
}

JacobianNetworkImpl::JacobianNetworkImpl(const NetworkConfig& config) {
  config.Check();
  REGNET_CHECK(config.has_jpn())
      << "network config '" << config.name
      << "' has jacobian_mode numerical: it has no Jacobian Prediction Network";
  entries_ = config.jacobian_mode == JacobianMode::kLearnedPose ? 6 : 2;
  const int c0 = config.feature_channels[0];
  input_ = register_module("input",
                           ReplicateConv(2 * c0 + 2, config.jpn_channels, 3));
  for (int i = 0; i < config.jpn_blocks; ++i) {
    blocks_.push_back(register_module("block" + std::to_string(i),
                                      ResidualBlock(config.jpn_channels)));
  }
  output_ = register_module(
      "output", ReplicateConv(config.jpn_channels, c0 * entries_, 1));
  torch::NoGradGuard no_grad;
  if (config.jpn_residual) {
    // A zero correction: an untrained model is exactly `regnet-nj`; the output
    // layer still gets gradients (it is linear in its weights).
    output_->weight.zero_();
  } else {
    // Whole-J mode: start from small Jacobian entries.
    output_->weight.mul_(0.1);
  }
  output_->bias.zero_();
}

torch::Tensor JacobianNetworkImpl::forward(const torch::Tensor& f1,
                                           const torch::Tensor& f2_warped) {
  REGNET_CHECK(f1.sizes() == f2_warped.sizes() && f1.dim() == 4)
      << "JPN expects f1 and warped f2 of equal [B,C,H,W] shape, got "
      << f1.sizes() << " and " << f2_warped.sizes();
  const int64_t b = f1.size(0), h = f1.size(2), w = f1.size(3);
  const auto opts = f1.options();
  const torch::Tensor xs = (torch::arange(w, opts) + 0.5) * (2.0 / w) - 1.0;
  const torch::Tensor ys = (torch::arange(h, opts) + 0.5) * (2.0 / h) - 1.0;
  const torch::Tensor coords = torch::stack({xs.view({1, w}).expand({h, w}),
                                             ys.view({h, 1}).expand({h, w})})
                                   .unsqueeze(0)
                                   .expand({b, 2, h, w});
  torch::Tensor x = F::leaky_relu(
      ForwardConv(input_, torch::cat({f1, f2_warped, coords}, 1)), kAct);
  for (auto& block : blocks_) x = block(x);
  // Channels-last output (same shape): LearnedJacobian's [B, H, W, C, k] view
  // of it is then contiguous, so the residual sum streams memory instead of
  // transposing the largest tensor of the level.
  return ForwardConv(output_, x.contiguous(at::MemoryFormat::ChannelsLast));
}

LearnedJacobian::LearnedJacobian(JacobianNetwork network, JacobianMode mode,
                                 bool residual, int learned_level)
    : network_(std::move(network)),
      mode_(mode),
      residual_(residual),
      learned_level_(learned_level) {
  REGNET_CHECK(mode != JacobianMode::kNumerical)
      << "LearnedJacobian needs a learned Jacobian mode";
}

at::Tensor LearnedJacobian::PoseJacobian(const WarpState& state) {
  if (state.level != learned_level_) return numerical_.PoseJacobian(state);
  const torch::Tensor valid = state.valid.to(state.f1.dtype());
  const torch::Tensor f2w = state.f2_warped * valid;
  torch::Tensor out = network_->forward(state.f1, f2w);
  const int64_t b = out.size(0), h = out.size(2), w = out.size(3);
  const int64_t c = state.f1.size(1);
  const int64_t k = network_->entries_per_channel();
  // [B, C*k, H, W] -> [B, H, W, C, k].
  out = out.view({b, c, k, h, w}).permute({0, 3, 4, 1, 2});
  // The residual correction is scaled down: Adam's first updates move every
  // output weight by ~lr, which at l0 otherwise swamps the (small) numerical
  // Jacobian of smooth coarse features and stalls the level-0 LM.
  constexpr double kResidualScale = 0.01;
  if (mode_ == JacobianMode::kLearnedPose) {
    if (!residual_) return out.contiguous();
    return ChainPoseJacobian(NumericalFeatureGradient(state.f2, state.uv),
                             state.duv_ddelta, out, kResidualScale);
  }
  out = out.contiguous();
  if (residual_) {
    out = kResidualScale * out +
          NumericalFeatureGradient(state.f2, state.uv.to(state.f2.dtype()));
  }
  return ChainPoseJacobian(out, state.duv_ddelta);
}

}  // namespace regnet
