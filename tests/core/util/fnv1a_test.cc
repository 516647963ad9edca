#include "core/util/fnv1a.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "core/util/check.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

TEST(Fnv1a, KnownValues) {
  EXPECT_EQ(Fnv1a64Hex(""), "cbf29ce484222325");
  EXPECT_EQ(Fnv1a64Hex("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(Fnv1a64("a", 1), 0xaf63dc4c8601ec8cull);
}

TEST(Fnv1a, PiecesHashAsTheirConcatenation) {
  const std::string text = "direct image-to-image pose registration";
  for (size_t cut = 0; cut <= text.size(); cut += 7) {
    const uint64_t first = Fnv1a64(text.data(), cut);
    EXPECT_EQ(Fnv1a64(text.data() + cut, text.size() - cut, first),
              Fnv1a64(text.data(), text.size()))
        << "cut at " << cut;
  }
}

TEST(Fnv1a, FileHashIsTheHashOfItsBytes) {
  const std::string dir = test::MakeTempDir("fnv1a");
  // Longer than one read buffer (1 MiB), so the file is hashed in pieces.
  std::string bytes(3 * (1 << 19) + 17, '\0');
  for (size_t i = 0; i < bytes.size(); ++i)
    bytes[i] = static_cast<char>(i * 131);
  std::ofstream(dir + "/data.bin", std::ios::binary) << bytes;
  EXPECT_EQ(HashFileHex(dir + "/data.bin"), Fnv1a64Hex(bytes));
  EXPECT_THROW(HashFileHex(dir + "/absent.bin"), Error);
}

}  // namespace
}  // namespace regnet
