#pragma once

// The process group of a data-parallel run on torch c10d: a TCP store hosted by
// rank 0 for the rendezvous, then Gloo (or NCCL for CUDA tensors where
// LibTorch has it) for the collectives. Internal LibTorch header of core/nn
// (trainer, tests).

#include <torch/torch.h>

#include <memory>
#include <vector>

#include "core/nn/distributed.h"

namespace regnet {

class DataParallelGroup {
 public:
  // Joins the group: blocks until all options.world_size ranks have met at
  // options.master_addr:master_port, or throws regnet::Error after
  // options.timeout_seconds. Tensors passed later live on `device`.
  DataParallelGroup(const DistributedOptions& options,
                    const torch::Device& device);
  ~DataParallelGroup();

  int rank() const { return options_.rank; }
  int world_size() const { return options_.world_size; }

  // Sums `tensor` over the ranks in place. Throws regnet::Error when a rank
  // died or none answered within the timeout.
  void AllReduceSum(torch::Tensor* tensor);
  // Overwrites `tensors` with rank 0's values.
  void BroadcastFromRankZero(std::vector<torch::Tensor>* tensors);
  // Returns when every rank has reached it.
  void Barrier();

 private:
  struct Impl;
  DistributedOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace regnet
