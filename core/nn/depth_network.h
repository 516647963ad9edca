#pragma once

// The depth-basis network (paper Sec. 3.1, after BA-Net): N depth bases B and
// initial weights w per image, D = ReLU(w^T B), at the finest feature level
// (l3). The weights are refined jointly with the pose at l3 (monocular mode).
// Internal LibTorch header of core.

#include <torch/nn.h>

#include "core/nn/feature_network.h"
#include "core/nn/network_config.h"

namespace regnet {

struct DepthBasisOutput {
  torch::Tensor bases;    // [B, N, Hf, Wf], Hf x Wf the finest (level-3) grid
  torch::Tensor weights;  // [B, N] initial weights w
};

// image -> conv block -> blur-pool -> conv block -> blur-pool (now 1/4) ->
// dilated conv blocks (dilation 2, 4) for context -> 1x1 conv to the N bases;
// the weights come from a global average of the context features through a
// linear layer. Initialised so that w^T B starts near 2 (depth units): a
// positive depth everywhere, so the first warps are valid.
class DepthNetworkImpl : public torch::nn::Module {
 public:
  explicit DepthNetworkImpl(const NetworkConfig& config);
  // images: (B, 3, H, W) RGB in [0, 1] at the config's input size.
  DepthBasisOutput forward(const torch::Tensor& images);

 private:
  NetworkConfig config_;
  ConvBlock block1_{nullptr}, block2_{nullptr}, context1_{nullptr},
      context2_{nullptr};
  BlurPool pool1_{nullptr}, pool2_{nullptr};
  torch::nn::Conv2d bases_{nullptr};
  torch::nn::Linear weights_{nullptr};
};
TORCH_MODULE(DepthNetwork);

}  // namespace regnet
