#include "core/nn/regnet_model.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <torch/torch.h>

#include <string>
#include <utility>
#include <vector>

#include "core/nn/regnet_model_torch.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

std::string SavedTinyModel(const std::string& dir) {
  torch::manual_seed(3);
  RegNetModel model(NetworkConfig::Preset("tiny"));
  const std::string path = dir + "/tiny.pt";
  SaveModel(model, path, "seed=3\n");
  return path;
}

std::string LoadError(const std::string& path) {
  try {
    LoadModel(path, torch::kCPU);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(RegNetModel, SavedModelLoadsWithTheSameParameters) {
  const std::string path = SavedTinyModel(test::MakeTempDir("regnet_model"));
  torch::manual_seed(3);
  RegNetModel b(NetworkConfig::Preset("tiny"));
  RegNetModel loaded = LoadModel(path, torch::kCPU);
  auto saved = b->named_parameters(true);
  for (const auto& p : loaded->named_parameters(true))
    EXPECT_TRUE(torch::equal(p.value(), saved[p.key()])) << p.key();
}

uint32_t Le16(const std::string& b, size_t at) {
  return static_cast<uint8_t>(b[at]) |
         (static_cast<uint32_t>(static_cast<uint8_t>(b[at + 1])) << 8);
}

uint32_t Le32(const std::string& b, size_t at) {
  return Le16(b, at) | (Le16(b, at + 2) << 16);
}

// [begin, end) of every zip entry's data whose name contains "/data/" (the
// tensors), from the central directory (LibTorch's local headers leave the
// sizes to data descriptors).
std::vector<std::pair<size_t, size_t>> TensorDataRanges(const std::string& b) {
  std::vector<std::pair<size_t, size_t>> ranges;
  for (size_t at = b.find("PK\x01\x02"); at != std::string::npos;
       at = b.find("PK\x01\x02", at + 4)) {
    if (at + 46 > b.size()) break;
    const size_t size = Le32(b, at + 20);
    const std::string name = b.substr(at + 46, Le16(b, at + 28));
    const size_t local = Le32(b, at + 42);
    const size_t data = local + 30 + Le16(b, local + 26) + Le16(b, local + 28);
    if (name.find("/data/") != std::string::npos && size > 0)
      ranges.emplace_back(data, data + size);
  }
  return ranges;
}

// Flipping a byte inside the tensor data must not load silently as a
// different model: the zip's CRC-32s refuse it, naming the file.
TEST(RegNetModel, CorruptedTensorDataIsRefused) {
  const std::string dir = test::MakeTempDir("regnet_model");
  const std::string path = SavedTinyModel(dir);
  const std::string bytes = ReadFile(path);
  const auto ranges = TensorDataRanges(bytes);
  ASSERT_GT(ranges.size(), 10u);
  const std::string bad_path = dir + "/bad.pt";
  for (size_t i = 0; i < ranges.size(); i += 3) {
    const auto [begin, end] = ranges[i];
    for (size_t at : {begin, (begin + end) / 2, end - 1}) {
      std::string bad = bytes;
      bad[at] = static_cast<char>(bad[at] ^ 0x10);
      WriteFileAtomic(bad_path, bad);
      const std::string e = LoadError(bad_path);
      EXPECT_NE(e.find(bad_path + ": entry"), std::string::npos)
          << "byte " << at << " loaded: '" << e << "'";
      EXPECT_THROW(ReadModelInfo(bad_path), Error) << "byte " << at;
    }
  }
}

TEST(RegNetModel, TruncatedAndNonRegularFilesAreRefused) {
  const std::string dir = test::MakeTempDir("regnet_model");
  const std::string path = SavedTinyModel(dir);
  const std::string bytes = ReadFile(path);
  WriteFileAtomic(dir + "/short.pt", bytes.substr(0, bytes.size() - 100));
  EXPECT_NE(LoadError(dir + "/short.pt").find(dir + "/short.pt"),
            std::string::npos);
  const std::string fifo = dir + "/fifo.pt";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(LoadError(fifo).find("not a regular file"), std::string::npos);
  EXPECT_NE(LoadError(dir).find("is a directory"), std::string::npos);
  EXPECT_NE(LoadError(dir + "/missing.pt").find("no such file"),
            std::string::npos);
}

TEST(RegNetModel, ShippedModelsPassTheIntegrityCheck) {
  for (const char* name : {"regnet_cpu.pt", "learned_feature_cpu.pt"}) {
    const std::string path =
        std::string(REGNET_SOURCE_DIR) + "/samples/models/" + name;
    EXPECT_NO_THROW(ReadModelInfo(path)) << path;
  }
}

}  // namespace
}  // namespace regnet
