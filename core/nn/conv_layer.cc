#include "core/nn/conv_layer.h"

#include <ATen/Context.h>
#include <ATen/ops/mkldnn_convolution.h>

namespace regnet {
namespace {

namespace F = torch::nn::functional;

bool IsZeros(const torch::nn::detail::ConvNdOptions<2>& o) {
  return c10::get_if<torch::enumtype::kZeros>(&o.padding_mode()) != nullptr;
}

bool UsesOneDnn(const torch::nn::Conv2dImpl& conv, const torch::Tensor& x) {
  const torch::nn::detail::ConvNdOptions<2>& o = conv.options;
  return at::hasMKLDNN() && at::globalContext().userEnabledMkldnn() &&
         x.is_cpu() && x.scalar_type() == torch::kFloat && x.dim() == 4 &&
         c10::get_if<torch::ExpandingArray<2>>(&o.padding()) != nullptr &&
         (IsZeros(o) ||
          c10::get_if<torch::enumtype::kReplicate>(&o.padding_mode()));
}

}  // namespace

torch::nn::Conv2d ReplicateConv(int in_channels, int out_channels, int kernel,
                                int dilation) {
  return torch::nn::Conv2d(
      torch::nn::Conv2dOptions(in_channels, out_channels, kernel)
          .padding(dilation * (kernel / 2))
          .dilation(dilation)
          .padding_mode(torch::kReplicate));
}

torch::Tensor ForwardConv(torch::nn::Conv2d& conv, const torch::Tensor& x) {
  torch::nn::Conv2dImpl& c = *conv;
  if (!UsesOneDnn(c, x)) return conv->forward(x);
  const auto& o = c.options;
  const auto& padding = c10::get<torch::ExpandingArray<2>>(o.padding());
  torch::Tensor input = x;
  std::vector<int64_t> conv_padding = {(*padding)[0], (*padding)[1]};
  if (!IsZeros(o) && (conv_padding[0] > 0 || conv_padding[1] > 0)) {
    // Replicate padding pads first, as Conv2dImpl::forward does.
    input = F::pad(x, F::PadFuncOptions({conv_padding[1], conv_padding[1],
                                         conv_padding[0], conv_padding[0]})
                          .mode(torch::kReplicate));
    conv_padding = {0, 0};
  }
  return at::mkldnn_convolution(
      input.contiguous(input.suggest_memory_format()), c.weight,
      c.bias.defined() ? c10::optional<at::Tensor>(c.bias) : c10::nullopt,
      conv_padding, *o.stride(), *o.dilation(), o.groups());
}

}  // namespace regnet
