#include "core/nn/weight_average.h"

#include <torch/serialize.h>

#include <algorithm>
#include <sstream>

#include "core/util/check.h"
#include "core/util/file_util.h"

namespace regnet {

WeightAverage::WeightAverage(std::vector<torch::Tensor> parameters,
                             double decay, int64_t steps)
    : parameters_(std::move(parameters)), decay_(decay), steps_(steps) {
  REGNET_CHECK(decay >= 0 && decay < 1)
      << "the weight average's decay must be in [0, 1), got " << decay;
  Reset(steps);
}

void WeightAverage::Reset(int64_t steps) {
  torch::NoGradGuard no_grad;
  average_.clear();
  for (const torch::Tensor& p : parameters_) average_.push_back(p.clone());
  steps_ = steps;
}

void WeightAverage::Update() {
  torch::NoGradGuard no_grad;
  ++steps_;
  const double t = static_cast<double>(steps_);
  const double d = std::min(decay_, t / (t + 9.0));
  for (size_t i = 0; i < parameters_.size(); ++i) {
    average_[i].mul_(d).add_(parameters_[i], 1.0 - d);
  }
}

void WeightAverage::Swap() {
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < parameters_.size(); ++i) {
    const torch::Tensor w = parameters_[i].clone();
    parameters_[i].copy_(average_[i]);
    average_[i].copy_(w);
  }
}

void WeightAverage::Save(const std::string& path) const {
  std::ostringstream out;
  torch::save(average_, out);
  WriteFileAtomic(path, out.str());
}

void WeightAverage::Load(const std::string& path, int64_t steps) {
  CheckRegularFile(path);
  std::vector<torch::Tensor> loaded;
  torch::load(loaded, path);
  REGNET_CHECK(loaded.size() == parameters_.size())
      << path << ": holds " << loaded.size() << " averaged tensors, the "
      << "network has " << parameters_.size() << " parameters";
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < parameters_.size(); ++i) {
    REGNET_CHECK(loaded[i].sizes() == parameters_[i].sizes())
        << path << ": averaged tensor " << i << " has shape "
        << loaded[i].sizes() << ", the parameter " << parameters_[i].sizes();
    average_[i].copy_(loaded[i]);
  }
  steps_ = steps;
}

}  // namespace regnet
