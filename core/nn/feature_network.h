#pragma once

// The Feature Learning Network (paper Sec. 3.2, Fig. 3): a U-Net whose decoder
// emits feature maps at four levels for coarse-to-fine alignment. Internal
// LibTorch header of core (used by the model, the trainer and tests).

#include <torch/nn.h>

#include <vector>

#include "core/nn/network_config.h"

namespace regnet {

// conv3x3 -> LeakyReLU -> conv3x3 -> LeakyReLU.
class ConvBlockImpl : public torch::nn::Module {
 public:
  ConvBlockImpl(int in_channels, int out_channels, int dilation = 1);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Conv2d conv1_{nullptr}, conv2_{nullptr};
};
TORCH_MODULE(ConvBlock);

// Downsampling by 2: fixed depthwise binomial smoothing (3x3 or 5x5, replicate
// padding) followed by 2x2 average pooling (the paper's "average pooling after
// Gaussian smoothing"). No parameters.
class BlurPoolImpl : public torch::nn::Module {
 public:
  explicit BlurPoolImpl(int kernel_size);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  int kernel_size_;
  torch::Tensor kernel_;  // (1, 1, k, k) buffer
};
TORCH_MODULE(BlurPool);

// Per-image, per-channel standardisation of an RGB batch (B, 3, H, W) in [0,
// 1]: removes global gain and bias, so the features do not start from
// brightness constancy.
torch::Tensor StandardizeImages(const torch::Tensor& images);

class FeatureNetworkImpl : public torch::nn::Module {
 public:
  explicit FeatureNetworkImpl(const NetworkConfig& config);

  // images: (B, 3, H, W) float RGB in [0, 1] at the config's input size.
  // Returns the feature maps of levels 0..3 (coarsest first), level l of shape
  // (B, feature_channels[l], H / 2^(5-l), W / 2^(5-l)).
  std::vector<torch::Tensor> forward(const torch::Tensor& images);

 private:
  NetworkConfig config_;
  std::vector<ConvBlock> encoder_;        // scales 1/1 .. 1/32
  std::vector<BlurPool> pools_;           // before encoder_[1..5]
  std::vector<ConvBlock> decoder_;        // levels 0..3
  std::vector<torch::nn::Conv2d> heads_;  // 1x1, levels 0..3
};
TORCH_MODULE(FeatureNetwork);

}  // namespace regnet
