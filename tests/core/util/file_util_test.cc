#include "core/util/file_util.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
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

TEST(FileUtil, CheckRegularFileRefusesWhatCannotBeReadAsAFile) {
  const std::string dir = test::MakeTempDir("file_util");
  const std::string file = dir + "/a.bin", fifo = dir + "/fifo";
  WriteFileAtomic(file, "x");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NO_THROW(CheckRegularFile(file));
  const auto message = [](const std::string& path) {
    try {
      CheckRegularFile(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message(fifo).find("not a regular file"), std::string::npos);
  EXPECT_NE(message(dir).find("is a directory"), std::string::npos);
  EXPECT_NE(message(dir + "/missing").find("no such file"), std::string::npos);
  // ReadFile refuses the FIFO instead of blocking on it.
  EXPECT_THROW(ReadFile(fifo), Error);
}

TEST(AtomicOutput, CommitReplacingDirectoryReplacesAWholeTree) {
  namespace fs = std::filesystem;
  const fs::path dir = test::MakeTempDir("file_util");
  const fs::path target = dir / "out";
  fs::create_directories(target / "old_pair");
  std::ofstream(target / "old_pair" / "v0.png") << "old";
  {
    AtomicOutput out(target.string());
    fs::create_directories(fs::path(out.tmp_path()) / "new_pair");
    // A non-empty directory is not replaced by a plain Commit().
    EXPECT_THROW(out.Commit(), Error);
    out.CommitReplacingDirectory();
  }
  EXPECT_TRUE(fs::exists(target / "new_pair"));
  EXPECT_FALSE(fs::exists(target / "old_pair"));
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);  // no temporary and no old tree left
}

}  // namespace
}  // namespace regnet
