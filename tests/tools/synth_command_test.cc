#include "tools/synth_command.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "core/util/file_util.h"
#include "loaders/io/dataset.h"
#include "loaders/synth/synth_generator.h"
#include "tests/test_util.h"
#include "tests/tools/command_test_util.h"

namespace regnet {
namespace {

int Synth(std::vector<std::string> args) {
  args.insert(args.begin(), "synth");
  return test::RunCommand(args).exit_code;
}

TEST(SynthCommand, SameSeedGivesIdenticalBytesAtAnyJobCount) {
  const std::string dir = test::MakeTempDir("synth_command");
  const std::string a = dir + "/a.h5", b = dir + "/b.h5", c = dir + "/c.h5";
  const std::vector<std::string> common = {"--pairs", "5",     "--seed", "4",
                                           "--size",  "64x48", "--quiet"};
  auto with = [&](const std::string& out, const std::string& jobs,
                  const std::string& seed) {
    std::vector<std::string> args = common;
    args.insert(args.end(), {"--out", out, "--jobs", jobs});
    args[3] = seed;
    return args;
  };
  ASSERT_EQ(Synth(with(a, "1", "4")), 0);
  // HDF5 stores object times (1 s resolution) unless the writer turns them off:
  // wait past a second boundary so the comparison cannot pass by luck.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  ASSERT_EQ(Synth(with(b, "2", "4")), 0);
  ASSERT_EQ(Synth(with(c, "2", "5")), 0);
  // (Compared as booleans: a failure would otherwise print both files.)
  EXPECT_TRUE(ReadFile(a) == ReadFile(b))
      << "jobs 1 and jobs 2 wrote different bytes (HDF5 object timestamps?)";
  EXPECT_TRUE(ReadFile(a) != ReadFile(c))
      << "seeds 4 and 5 wrote the same file";
}

TEST(SynthCommand, WritesReadableDemonPairsThatMatchTheGenerator) {
  const std::string dir = test::MakeTempDir("synth_command");
  const std::string out = dir + "/s.h5";
  ASSERT_EQ(
      Synth({"--out", out, "--pairs", "3", "--seed", "2", "--size", "64x48",
             "--motion", "small", "--no-photometric", "--lossless", "--quiet"}),
      0);
  const auto dataset = OpenDataset(out);
  ASSERT_EQ(dataset->NumPairs(), 3u);
  SynthOptions options;
  options.width = 64;
  options.height = 48;
  options.motion = SynthMotionPreset::Small();
  options.photometric.enabled = false;
  const SynthGenerator generator(2, options);
  for (size_t i = 0; i < 3; ++i) {
    const ImagePair read = dataset->ReadPair(i);
    const ImagePair made = generator.Generate(static_cast<int64_t>(i));
    EXPECT_EQ(dataset->PairNames()[i], made.name);
    EXPECT_EQ(read.v0.image, made.v0.image);  // lossless WebP
    EXPECT_EQ(read.v1.image, made.v1.image);
    // Depth is stored as float16.
    for (size_t k = 0; k < made.v0.depth.size(); ++k) {
      ASSERT_NEAR(read.v0.depth.data()[k], made.v0.depth.data()[k],
                  1e-3 * made.v0.depth.data()[k]);
    }
    EXPECT_TRUE(read.v1.cam_from_world.rotation.isApprox(
        made.v1.cam_from_world.rotation, 1e-12));
    EXPECT_DOUBLE_EQ(read.v0.camera.fx, made.v0.camera.fx);
  }
}

TEST(SynthCommand, RejectsBadArguments) {
  const std::string dir = test::MakeTempDir("synth_command");
  EXPECT_NE(Synth({"--out", dir + "/x.h5", "--pairs", "2", "--size", "64by48",
                   "--quiet"}),
            0);
  EXPECT_NE(Synth({"--out", dir + "/x.h5", "--pairs", "2", "--motion", "huge",
                   "--quiet"}),
            0);
  EXPECT_NE(Synth({"--out", dir + "/x.h5", "--pairs", "2", "--textures",
                   dir + "/missing", "--quiet"}),
            0);
  EXPECT_NE(Synth({"--out", dir + "/x.h5", "--pairs", "0", "--quiet"}), 0);
}

TEST(SynthCommand, SeedMustBeANonNegativeInteger) {
  const std::string dir = test::MakeTempDir("synth_command");
  for (const char* seed : {"-1", "1.5", "abc", "18446744073709551616"}) {
    const test::CommandOutput run =
        test::RunCommand({"synth", "--out", dir + "/x.h5", "--pairs", "1",
                          "--seed", seed, "--size", "32x24", "--quiet"});
    EXPECT_NE(run.exit_code, 0) << seed;
    EXPECT_NE(run.err.find("--seed"), std::string::npos) << run.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.h5"));
  // The largest seed is accepted and printed as given.
  const test::CommandOutput run = test::RunCommand(
      {"synth", "--out", dir + "/y.h5", "--pairs", "1", "--seed",
       "18446744073709551615", "--size", "32x24", "--quiet"});
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("seed 18446744073709551615"), std::string::npos);
}

TEST(SynthCommand, RefusesToReplaceAnOutputWithoutForce) {
  const std::string dir = test::MakeTempDir("synth_command");
  for (const std::string& out : {dir + "/s.h5", dir + "/pairs"}) {
    const std::vector<std::string> args = {"--out",  out,     "--pairs", "2",
                                           "--size", "32x24", "--quiet"};
    ASSERT_EQ(Synth(args), 0);
    const test::CommandOutput refused = test::RunCommand(
        {"synth", "--out", out, "--pairs", "1", "--size", "32x24", "--quiet"});
    EXPECT_EQ(refused.exit_code, 1);
    EXPECT_NE(refused.err.find("already exists (pass --force"),
              std::string::npos)
        << refused.err;
    EXPECT_EQ(OpenDataset(out)->NumPairs(), 2u) << "the output was replaced";
    ASSERT_EQ(Synth({"--out", out, "--pairs", "1", "--size", "32x24", "--quiet",
                     "--force"}),
              0);
    EXPECT_EQ(OpenDataset(out)->NumPairs(), 1u);
  }
  // Only the two outputs: no temporary and no moved-aside tree is left.
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 2);
}

TEST(SynthCommand, SigintMidWriteRemovesTheTemporaryAndExits130) {
  const std::string dir = test::MakeTempDir("synth_signal");
  const test::SignalledRun run = test::RunAndSignalMidWrite(
      {"synth", "--out", dir + "/s.h5", "--pairs", "100000", "--size", "64x48",
       "--jobs", "1", "--quiet"},
      dir, SIGINT);
  ASSERT_TRUE(run.signalled_mid_write);
  ASSERT_TRUE(WIFEXITED(run.status)) << "signal " << WTERMSIG(run.status);
  EXPECT_EQ(WEXITSTATUS(run.status), 130);
  EXPECT_TRUE(run.entries.empty()) << run.entries.front();
}

TEST(SynthCommand, CallableWithOptions) {
  SynthCommandOptions options;
  options.out = test::MakeTempDir("synth_command") + "/pairs";
  options.pairs = 2;
  options.size = "32x24";
  options.jobs = 2;
  options.quiet = true;
  const test::CommandOutput run = test::CaptureOutput([&]() {
    SynthCommand(options);
    return 0;
  });
  EXPECT_NE(run.out.find("wrote 2 pairs (32x24"), std::string::npos) << run.out;
  EXPECT_EQ(OpenDataset(options.out)->NumPairs(), 2u);
}

TEST(SynthCommandOptions, CheckRefusesBadValues) {
  SynthCommandOptions options;
  options.out = "s.h5";
  options.pairs = 3;
  EXPECT_NO_THROW(options.Check());
  SynthCommandOptions bad = options;
  bad.out = "";
  test::ExpectRefused(bad, "--out");
  bad = options;
  bad.pairs = 0;
  test::ExpectRefused(bad, "--pairs");
  bad = options;
  bad.jobs = 0;
  test::ExpectRefused(bad, "--jobs");
  bad = options;
  bad.webp_method = 7;
  test::ExpectRefused(bad, "--webp-method");
  bad = options;
  bad.size = "32";
  test::ExpectRefused(bad, "--size");
  bad = options;
  bad.size = "100000x100000";
  test::ExpectRefused(bad, "--size");
  bad = options;
  bad.pairs = 100000001;
  test::ExpectRefused(bad, "--pairs");
}

}  // namespace
}  // namespace regnet
