// The rendezvous options of data-parallel training (torch-free).
#include "core/nn/distributed.h"

#include <algorithm>
#include <cstdlib>
#include <string>

#include "core/util/check.h"

namespace regnet {
namespace {

// A non-negative integer of at most 9 digits (no sign, no spaces), so that
// "abc", "-1" and "1e3" are refused instead of read as 0 or wrapped.
int ParseCount(const char* name, const std::string& text) {
  REGNET_CHECK(!text.empty() && text.size() <= 9 &&
               std::all_of(text.begin(), text.end(),
                           [](char ch) { return ch >= '0' && ch <= '9'; }))
      << name << "='" << text << "' is not a non-negative integer";
  return std::stoi(text);
}

}  // namespace

void DistributedOptions::Check() const {
  REGNET_CHECK(world_size >= 1)
      << "WORLD_SIZE (--world-size) must be >= 1, got " << world_size;
  REGNET_CHECK(rank >= 0 && rank < world_size)
      << "RANK (--rank) must be in [0, WORLD_SIZE = " << world_size << "), got "
      << rank;
  REGNET_CHECK(local_rank >= 0)
      << "LOCAL_RANK (--local-rank) must be >= 0, got " << local_rank;
  REGNET_CHECK(master_port >= 1 && master_port <= 65535)
      << "MASTER_PORT (--master-port) must be in [1, 65535], got "
      << master_port;
  REGNET_CHECK(timeout_seconds > 0)
      << "the distributed timeout (--dist-timeout) must be > 0 s, got "
      << timeout_seconds;
  REGNET_CHECK(world_size == 1 || !master_addr.empty())
      << "MASTER_ADDR (--master-addr), the host of rank 0, is required when "
         "WORLD_SIZE is "
      << world_size;
}

void ReadDistributedEnvironment(DistributedOptions* options) {
  auto count = [](const char* name, int* value) {
    if (const char* text = std::getenv(name)) *value = ParseCount(name, text);
  };
  count("WORLD_SIZE", &options->world_size);
  count("RANK", &options->rank);
  count("LOCAL_RANK", &options->local_rank);
  count("MASTER_PORT", &options->master_port);
  if (const char* addr = std::getenv("MASTER_ADDR"))
    options->master_addr = addr;
}

}  // namespace regnet
