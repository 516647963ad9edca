#include "core/nn/distributed_torch.h"

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#ifdef USE_C10D_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <exception>
#include <string>

#include "core/util/check.h"

namespace regnet {
namespace {

std::chrono::milliseconds Timeout(const DistributedOptions& o) {
  return std::chrono::milliseconds(
      static_cast<int64_t>(std::ceil(o.timeout_seconds * 1000.0)));
}

bool IsLoopback(const std::string& host) {
  return host == "localhost" || host.rfind("127.", 0) == 0 || host == "::1";
}

// Gloo's network device: the interface GLOO_SOCKET_IFNAME names (as in
// PyTorch), loopback for a single-machine run, else this host's address.
std::shared_ptr<::gloo::transport::Device> GlooDevice(
    const std::string& master_addr) {
  if (const char* ifname = std::getenv("GLOO_SOCKET_IFNAME"))
    return c10d::ProcessGroupGloo::createDeviceForInterface(ifname);
  if (IsLoopback(master_addr))
    return c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1");
  return c10d::ProcessGroupGloo::createDefaultDevice();
}

std::string Where(const DistributedOptions& o) {
  return "rank " + std::to_string(o.rank) + " of " +
         std::to_string(o.world_size);
}

}  // namespace

struct DataParallelGroup::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroup> group;
  // Gloo reduces CPU tensors: tensors on another device go through a host
  // copy (NCCL reduces CUDA tensors in place).
  bool host_copy = false;
};

DataParallelGroup::DataParallelGroup(const DistributedOptions& options,
                                     const torch::Device& device)
    : options_(options), impl_(std::make_unique<Impl>()) {
  options.Check();
  // A peer that died closes its sockets; writing to them must raise an error
  // in the collective, not end this process silently.
  std::signal(SIGPIPE, SIG_IGN);
  const std::string addr =
      options.master_addr + ":" + std::to_string(options.master_port);
  try {
    c10d::TCPStoreOptions so;
    so.port = static_cast<uint16_t>(options.master_port);
    so.isServer = options.rank == 0;
    so.numWorkers = options.world_size;
    so.waitWorkers = true;
    so.timeout = Timeout(options);
    impl_->store = c10::make_intrusive<c10d::TCPStore>(options.master_addr, so);
#ifdef USE_C10D_NCCL
    if (device.is_cuda()) {
      auto no = c10d::ProcessGroupNCCL::Options::create();
      no->timeout = Timeout(options);
      impl_->group = c10::make_intrusive<c10d::ProcessGroupNCCL>(
          impl_->store, options.rank, options.world_size, no);
    }
#endif
    if (!impl_->group) {
      auto go = c10d::ProcessGroupGloo::Options::create(Timeout(options));
      go->devices.push_back(GlooDevice(options.master_addr));
      go->threads = 1;
      impl_->group = c10::make_intrusive<c10d::ProcessGroupGloo>(
          impl_->store, options.rank, options.world_size, go);
      impl_->host_copy = !device.is_cpu();
    }
  } catch (const std::exception& e) {
    REGNET_THROW() << Where(options) << ": the rendezvous at " << addr
                   << " did not complete within " << options.timeout_seconds
                   << " s (are all " << options.world_size
                   << " ranks started with the same MASTER_ADDR and "
                      "MASTER_PORT?): "
                   << e.what();
  }
}

DataParallelGroup::~DataParallelGroup() = default;

namespace {

void Wait(const c10::intrusive_ptr<c10d::Work>& work,
          const DistributedOptions& o, const char* what) {
  try {
    work->wait();
  } catch (const std::exception& e) {
    REGNET_THROW() << Where(o) << ": " << what
                   << " failed: another rank died or did not answer within "
                   << o.timeout_seconds << " s: " << e.what();
  }
}

}  // namespace

void DataParallelGroup::AllReduceSum(torch::Tensor* tensor) {
  std::vector<torch::Tensor> t = {impl_->host_copy ? tensor->cpu() : *tensor};
  c10d::AllreduceOptions ao;
  ao.reduceOp = c10d::ReduceOp::SUM;
  Wait(impl_->group->allreduce(t, ao), options_, "all-reduce");
  if (impl_->host_copy) tensor->copy_(t[0]);
}

void DataParallelGroup::BroadcastFromRankZero(
    std::vector<torch::Tensor>* tensors) {
  for (torch::Tensor& tensor : *tensors) {
    std::vector<torch::Tensor> t = {impl_->host_copy ? tensor.cpu() : tensor};
    c10d::BroadcastOptions bo;
    bo.rootRank = 0;
    Wait(impl_->group->broadcast(t, bo), options_, "broadcast");
    if (impl_->host_copy) tensor.copy_(t[0]);
  }
}

void DataParallelGroup::Barrier() {
  Wait(impl_->group->barrier(), options_, "barrier");
}

}  // namespace regnet
