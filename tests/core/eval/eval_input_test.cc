#include "core/eval/eval_input.h"

#include <gtest/gtest.h>

#include "core/util/check.h"
#include "core/util/file_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

TEST(DataFileLabel, IsTheFileNameWithoutExtension) {
  EXPECT_EQ(DataFileLabel("/x/y/sun3d_dev.h5"), "sun3d_dev");
  EXPECT_EQ(DataFileLabel("/x/tum_seq/"), "tum_seq");
  EXPECT_EQ(DataFileLabel("plain"), "plain");
}

// FNV-1a 64 of the bytes: "a" hashes to the published test vector.
TEST(HashFile, IsFnv1a64OfTheBytes) {
  const std::string dir = test::MakeTempDir("eval_hash");
  WriteFileAtomic(dir + "/a", "a");
  WriteFileAtomic(dir + "/b", "b");
  EXPECT_EQ(HashFile(dir + "/a"), "fnv1a64:af63dc4c8601ec8c");
  EXPECT_NE(HashFile(dir + "/b"), HashFile(dir + "/a"));
  EXPECT_THROW(HashFile(dir + "/missing"), Error);
}

}  // namespace
}  // namespace regnet
