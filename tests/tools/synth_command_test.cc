#include "tools/synth_command.h"

#include <gtest/gtest.h>

#include <chrono>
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
}

}  // namespace
}  // namespace regnet
