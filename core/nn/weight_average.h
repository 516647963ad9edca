#pragma once

// An exponential moving average of a network's weights (Polyak averaging),
// the weights a training run keeps. Internal LibTorch header of core.

#include <torch/types.h>

#include <cstdint>
#include <string>
#include <vector>

namespace regnet {

// After the t-th optimiser step (t counted from 1 over the whole run),
//   average = d_t average + (1 - d_t) w,   d_t = min(decay, t / (t + 9)),
// so the first steps replace rather than blend with the initialisation. With
// a constant learning rate the weights w keep jumping around the optimum by
// the last batches' noise; the average of the last ~1 / (1 - decay) steps
// has less of it, and it is what validation and the model file use.
class WeightAverage {
 public:
  // Averages `parameters` (tensors shared with the network), starting from
  // their current values after `steps` steps. decay in [0, 1).
  WeightAverage(std::vector<torch::Tensor> parameters, double decay,
                int64_t steps = 0);

  // Restarts from the parameters' current values after `steps` steps.
  void Reset(int64_t steps);
  // Folds in the parameters' current values; call after each optimiser step.
  void Update();
  // Exchanges the parameters' values with the average's; twice restores them.
  void Swap();

  int64_t steps() const { return steps_; }
  // The averaged values, in the order of the parameters.
  const std::vector<torch::Tensor>& values() const { return average_; }

  // Writes the averaged values to `path` (atomically); Load reads them back
  // into this average, checking that they match the parameters' shapes.
  void Save(const std::string& path) const;
  void Load(const std::string& path, int64_t steps);

 private:
  std::vector<torch::Tensor> parameters_;
  std::vector<torch::Tensor> average_;
  double decay_;
  int64_t steps_;
};

// Swaps a network's weights with their average for the scope (no-op for a
// null average): validation and saving see the averaged weights.
class ScopedAveragedWeights {
 public:
  explicit ScopedAveragedWeights(WeightAverage* average) : average_(average) {
    if (average_) average_->Swap();
  }
  ~ScopedAveragedWeights() {
    if (average_) average_->Swap();
  }
  ScopedAveragedWeights(const ScopedAveragedWeights&) = delete;
  ScopedAveragedWeights& operator=(const ScopedAveragedWeights&) = delete;

 private:
  WeightAverage* average_;
};

}  // namespace regnet
