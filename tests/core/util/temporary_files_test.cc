#include "core/util/temporary_files.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/util/file_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

namespace fs = std::filesystem;

// The PID of a child that has exited and been reaped: no process has it.
long DeadPid() {
  const pid_t child = fork();
  if (child == 0) _exit(0);
  int status = 0;
  waitpid(child, &status, 0);
  return child;
}

void Touch(const fs::path& path) { std::ofstream(path) << "x"; }

std::vector<std::string> Entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir))
    names.push_back(e.path().filename().string());
  return names;
}

TEST(TemporaryOwnerPid, ReadsThePidOfTemporaryNamesOnly) {
  EXPECT_EQ(TemporaryOwnerPid(".out.h5.tmp1234_0"), 1234);
  EXPECT_EQ(TemporaryOwnerPid(".a.tmp.b.tmp77_12"), 77);
  EXPECT_EQ(TemporaryOwnerPid("out.h5.tmp1234_0"), -1);  // not hidden
  EXPECT_EQ(TemporaryOwnerPid(".out.h5.tmp1234"), -1);
  EXPECT_EQ(TemporaryOwnerPid(".out.h5.tmp_0"), -1);
  EXPECT_EQ(TemporaryOwnerPid(".out.h5.tmp12x4_0"), -1);
  EXPECT_EQ(TemporaryOwnerPid(".out.h5.tmp1234_"), -1);
  EXPECT_EQ(TemporaryOwnerPid(".bashrc"), -1);
}

TEST(RemoveStaleTemporaries, RemovesThoseOfDeadProcessesAndKeepsTheRest) {
  const fs::path dir = test::MakeTempDir("temporary_files");
  const long dead = DeadPid();
  const std::string dead_file = ".out.h5.tmp" + std::to_string(dead) + "_0";
  const std::string dead_dir = ".pairs.tmp" + std::to_string(dead) + "_3";
  Touch(dir / dead_file);
  fs::create_directories(dir / dead_dir / "pair0");
  Touch(dir / dead_dir / "pair0" / "v0.png");
  // PID 1 always runs; our own temporaries are in use.
  const std::string live = ".x.tmp1_0";
  const std::string own = ".y.tmp" + std::to_string(getpid()) + "_0";
  Touch(dir / live);
  Touch(dir / own);
  Touch(dir / "result.h5");

  EXPECT_EQ(RemoveStaleTemporaries(dir.string()), 2);
  EXPECT_FALSE(fs::exists(dir / dead_file));
  EXPECT_FALSE(fs::exists(dir / dead_dir));
  EXPECT_TRUE(fs::exists(dir / live));
  EXPECT_TRUE(fs::exists(dir / own));
  EXPECT_TRUE(fs::exists(dir / "result.h5"));
}

TEST(RemoveStaleTemporaries, TheFirstAtomicWriteIntoADirectoryRunsIt) {
  const fs::path dir = test::MakeTempDir("temporary_files");
  const std::string stale = ".model.pt.tmp" + std::to_string(DeadPid()) + "_0";
  Touch(dir / stale);
  WriteFileAtomic((dir / "model.pt").string(), "weights");
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"model.pt"});
}

TEST(RegisteredTemporaries, AreRemovedUntilUnregistered) {
  const fs::path dir = test::MakeTempDir("temporary_files");
  const fs::path file = dir / ".f.tmp1_0", tree = dir / ".d.tmp1_1";
  const fs::path kept = dir / ".k.tmp1_2";
  Touch(file);
  Touch(kept);
  fs::create_directories(tree / "a" / "b");
  Touch(tree / "a" / "b" / "c.exr");
  Touch(tree / "a" / ".hidden");
  const int before = NumRegisteredTemporaries();
  RegisterTemporary(file.string());
  RegisterTemporary(tree.string());
  RegisterTemporary(kept.string());
  UnregisterTemporary(kept.string());
  EXPECT_EQ(NumRegisteredTemporaries(), before + 2);
  EXPECT_EQ(RemoveRegisteredTemporaries(), 2);
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(tree));
  EXPECT_TRUE(fs::exists(kept));
  UnregisterTemporary(file.string());
  UnregisterTemporary(tree.string());
  EXPECT_EQ(NumRegisteredTemporaries(), before);
}

TEST(RegisteredTemporaries, AtomicOutputRegistersUntilCommitted) {
  const fs::path dir = test::MakeTempDir("temporary_files");
  const int before = NumRegisteredTemporaries();
  {
    AtomicOutput out((dir / "a.txt").string());
    EXPECT_EQ(NumRegisteredTemporaries(), before + 1);
    Touch(out.tmp_path());
    out.Commit();
    EXPECT_EQ(NumRegisteredTemporaries(), before);
  }
  {
    AtomicOutput out((dir / "b.txt").string());
    EXPECT_EQ(NumRegisteredTemporaries(), before + 1);
  }
  EXPECT_EQ(NumRegisteredTemporaries(), before);
}

// A child writes through AtomicOutput and is signalled before it commits: the
// handler removes the temporary and exits with 128 + the signal.
void ExpectSignalRemovesTemporary(int signal_number) {
  const fs::path dir = test::MakeTempDir("temporary_files");
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    InstallTemporaryCleanupHandlers();
    AtomicOutput out((dir / "tree").string());
    fs::create_directories(fs::path(out.tmp_path()) / "pair");
    Touch(fs::path(out.tmp_path()) / "pair" / "v0.png");
    const char byte = 1;
    (void)!write(ready[1], &byte, 1);
    for (;;) pause();
  }
  close(ready[1]);
  char byte = 0;
  ASSERT_EQ(read(ready[0], &byte, 1), 1);
  close(ready[0]);
  ASSERT_EQ(Entries(dir).size(), 1u);  // the temporary
  kill(child, signal_number);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 128 + signal_number);
  EXPECT_TRUE(Entries(dir).empty());
}

TEST(InstallTemporaryCleanupHandlers, SigintRemovesTemporariesAndExits130) {
  ExpectSignalRemovesTemporary(SIGINT);
}

TEST(InstallTemporaryCleanupHandlers, SigtermRemovesTemporariesAndExits143) {
  ExpectSignalRemovesTemporary(SIGTERM);
}

}  // namespace
}  // namespace regnet
