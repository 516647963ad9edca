#include "core/util/file_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/util/check.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

TEST(FileUtil, IsFileAndIsDirTellTheKindOfPath) {
  const std::string dir = test::MakeTempDir("file_util");
  const std::string file = dir + "/a.txt";
  WriteFileAtomic(file, "x");
  EXPECT_TRUE(IsFile(file));
  EXPECT_FALSE(IsDir(file));
  EXPECT_TRUE(IsDir(dir));
  EXPECT_FALSE(IsFile(dir));
  EXPECT_FALSE(IsFile(dir + "/missing"));
  EXPECT_FALSE(IsDir(dir + "/missing"));
  // A path through a regular file is an error for std::filesystem; here it is
  // simply absent.
  EXPECT_FALSE(IsFile(file + "/below"));
  EXPECT_FALSE(IsDir(file + "/below"));
}

TEST(FileUtil, WriteFileAtomicReplacesAndReadFileReadsBack) {
  const std::string dir = test::MakeTempDir("file_util");
  const std::string file = dir + "/b.bin";
  WriteFileAtomic(file, std::string("one\0two", 7));
  EXPECT_EQ(ReadFile(file), std::string("one\0two", 7));
  WriteFileAtomic(file, "three");
  EXPECT_EQ(ReadFile(file), "three");
  // Nothing but the file itself is left in the directory.
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);
  EXPECT_THROW(ReadFile(dir + "/missing"), Error);
}

}  // namespace
}  // namespace regnet
