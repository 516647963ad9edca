#pragma once

// Data-parallel training over several processes (ranks) on torch c10d: the
// rendezvous options, read the way torchrun and Slurm launch jobs
// (MASTER_ADDR, MASTER_PORT, WORLD_SIZE, RANK, LOCAL_RANK). Torch-free; the
// process group itself is internal to the engine (distributed_torch.h).

#include <string>

namespace regnet {

struct DistributedOptions {
  // Number of ranks (WORLD_SIZE); 1 trains in this process alone, without a
  // process group.
  int world_size = 1;
  // This process's rank in [0, world_size) (RANK); rank 0 hosts the
  // rendezvous store and alone writes checkpoints, the log and the model.
  int rank = 0;
  // The rank on this machine (LOCAL_RANK); picks the GPU "cuda:LOCAL_RANK"
  // when the device is "cuda" without an index.
  int local_rank = 0;
  // Host name or address of rank 0 (MASTER_ADDR); required when
  // world_size > 1.
  std::string master_addr;
  // TCP port of rank 0's rendezvous store (MASTER_PORT), in [1, 65535].
  int master_port = 29500;
  // Seconds a rank waits for the rendezvous or for one collective before it
  // ends the run with an error (a rank that died, stalled or never started).
  double timeout_seconds = 300.0;

  bool IsDistributed() const { return world_size > 1; }
  // Throws regnet::Error naming the variable (and flag) of a bad value.
  void Check() const;
};

// Sets the fields of `options` whose variables (WORLD_SIZE, RANK, LOCAL_RANK,
// MASTER_ADDR, MASTER_PORT) are set in the environment; leaves the others.
// Throws regnet::Error for a value that is not a non-negative integer.
void ReadDistributedEnvironment(DistributedOptions* options);

}  // namespace regnet
