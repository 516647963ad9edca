// Fuzz-style robustness of model files: a tiny model saved by SaveModel is
// mutated 1000 times (bits flipped, bytes and 4-byte words overwritten, ranges
// deleted or inserted, the file truncated), half of the mutations aimed at
// the zip's headers and directory. Loading each must either refuse it with
// regnet::Error or give bit-identical parameters, buffers and configuration:
// never a crash, another exception or a silently different model. Labelled
// "fuzz"; scripts/test.sh also runs it under AddressSanitizer and
// UndefinedBehaviorSanitizer.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "core/nn/regnet_model.h"
#include "core/nn/regnet_model_torch.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

constexpr int kMutations = 1000;

// Whether two tensors hold the same dtype, shape and bytes.
bool BitIdentical(const torch::Tensor& a, const torch::Tensor& b) {
  if (a.scalar_type() != b.scalar_type() || a.sizes() != b.sizes())
    return false;
  const torch::Tensor ca = a.contiguous(), cb = b.contiguous();
  return std::memcmp(ca.data_ptr(), cb.data_ptr(), ca.nbytes()) == 0;
}

// "" when `loaded` has exactly the configuration, parameters and buffers of
// `saved`, else the first difference.
std::string ModelDifference(RegNetModel& saved, RegNetModel& loaded) {
  if (saved->config().ToString() != loaded->config().ToString())
    return "configuration " + loaded->config().ToString();
  for (const bool buffers : {false, true}) {
    auto a =
        buffers ? saved->named_buffers(true) : saved->named_parameters(true);
    auto b =
        buffers ? loaded->named_buffers(true) : loaded->named_parameters(true);
    if (a.size() != b.size()) return "another number of tensors";
    for (const auto& t : b) {
      if (!a.contains(t.key())) return "tensor " + t.key() + " added";
      if (!BitIdentical(t.value(), a[t.key()])) return "tensor " + t.key();
    }
  }
  return "";
}

// Offsets of the zip's structure: the 64 bytes after every local header,
// central-directory entry and end-of-directory signature.
std::vector<size_t> StructureOffsets(const std::string& bytes) {
  std::vector<size_t> offsets;
  for (const char* sig : {"PK\x03\x04", "PK\x01\x02", "PK\x05\x06"}) {
    for (size_t at = bytes.find(sig); at != std::string::npos;
         at = bytes.find(sig, at + 1)) {
      for (size_t k = 0; k < 64 && at + k < bytes.size(); ++k)
        offsets.push_back(at + k);
    }
  }
  return offsets;
}

// One mutation of `bytes`; `aim` holds the offsets a mutation favours.
std::string Mutate(const std::string& bytes, const std::vector<size_t>& aim,
                   std::mt19937* rng) {
  auto pos = [&](size_t n) {
    return std::uniform_int_distribution<size_t>(0, n - 1)(*rng);
  };
  std::string s = bytes;
  const size_t at = pos(2) == 0 ? aim[pos(aim.size())] : pos(s.size());
  switch (pos(6)) {
    case 0:
      s[at] = static_cast<char>(s[at] ^ (1 << pos(8)));
      break;
    case 1:
      s[at] = static_cast<char>(pos(256));
      break;
    case 2:  // a 4-byte word: a size, an offset or a CRC
      for (size_t k = 0; k < 4 && at + k < s.size(); ++k)
        s[at + k] = static_cast<char>(pos(256));
      break;
    case 3:
      s.erase(at, 1 + pos(64));
      break;
    case 4:
      s.insert(at, std::string(1 + pos(16), static_cast<char>(pos(256))));
      break;
    default:
      s.resize(at);
      break;
  }
  return s;
}

TEST(ModelFileFuzz, MutatedModelsAreRefusedOrLoadIdentically) {
  const std::string dir = test::MakeTempDir("model_fuzz");
  torch::manual_seed(11);
  RegNetModel saved(NetworkConfig::Preset("tiny"));
  const std::string path = dir + "/tiny.pt";
  SaveModel(saved, path, "seed=11\n");
  const std::string bytes = ReadFile(path);
  {
    RegNetModel loaded = LoadModel(path, torch::kCPU);
    ASSERT_EQ(ModelDifference(saved, loaded), "");
  }
  const std::vector<size_t> aim = StructureOffsets(bytes);
  ASSERT_FALSE(aim.empty());
  std::mt19937 rng(41);
  const std::string bad_path = dir + "/mutated.pt";
  int accepted = 0, refused = 0;
  for (int i = 0; i < kMutations; ++i) {
    const std::string mutated = Mutate(bytes, aim, &rng);
    WriteFileAtomic(bad_path, mutated);
    try {
      RegNetModel loaded = LoadModel(bad_path, torch::kCPU);
      ++accepted;
      ASSERT_EQ(ModelDifference(saved, loaded), "")
          << "mutation " << i << " loaded as another model";
    } catch (const Error&) {
      ++refused;
    } catch (const std::exception& e) {
      FAIL() << "mutation " << i << " threw something else: " << e.what();
    }
  }
  RecordProperty("accepted", accepted);
  RecordProperty("refused", refused);
  // Both outcomes occur: some header fields are not used by the reader.
  EXPECT_GT(refused, kMutations / 2);
  EXPECT_GT(accepted, 0);
}

}  // namespace
}  // namespace regnet
