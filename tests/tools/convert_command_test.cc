// `regnet convert` end to end on synthetic files: h5 -> directory -> h5 round
// trip, --select, --shard, and bad inputs (non-zero exit, one line, no output).
#include "tools/convert_command.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "core/util/check.h"
#include "loaders/io/dataset.h"
#include "loaders/io/demon_codec.h"
#include "tests/test_util.h"
#include "tests/tools/command_test_util.h"
#include "tests/tools/synthetic_file.h"

namespace regnet {
namespace {

namespace fs = std::filesystem;

int Convert(const std::vector<std::string>& args) {
  return test::RunCommand(args).exit_code;
}

Frame TestFrame(int w, int h, int seed) {
  Frame f;
  f.image = ImageRgb8(w, h, 3);
  f.depth = ImageF(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        f.image.at(x, y, c) = static_cast<uint8_t>(
            (x * 7 + y * 11 + c * 40 + seed * 29) ^ (x * y));
      }
      f.depth.at(x, y) =
          (x + y) % 9 == 0 ? 0.f : 0.7f + 0.013f * x + 0.021f * y;
    }
  }
  f.camera.fx = 30.5 + seed;
  f.camera.fy = 31.25;
  f.camera.cx = w / 2.0;
  f.camera.cy = h / 2.0 + 0.1;
  f.cam_from_world.rotation =
      Eigen::AngleAxisd(0.2 * seed + 0.1, Eigen::Vector3d(1, 2, 3).normalized())
          .toRotationMatrix();
  f.cam_from_world.translation = Eigen::Vector3d(0.1 * seed, 1.0 / 7.0, -0.3);
  return f;
}

// Writes a lossless h5 with pairs "p0".."p{n-1}" and returns them.
std::vector<ImagePair> WriteInput(const std::string& path, int n) {
  std::vector<ImagePair> pairs;
  WriteOptions options;
  options.lossless = true;
  auto writer = CreatePairWriter(path, options);
  for (int i = 0; i < n; ++i) {
    ImagePair p;
    p.name = "p" + std::to_string(i);
    p.v0 = TestFrame(24, 18, 2 * i);
    p.v1 = TestFrame(24, 18, 2 * i + 1);
    writer->Write(p);
    pairs.push_back(p);
  }
  writer->Commit();
  return pairs;
}

std::vector<std::string> Names(const std::string& path) {
  return OpenDataset(path)->PairNames();
}

TEST(ConvertCommand, H5ToDirectoryToH5RoundTrip) {
  const std::string dir = test::MakeTempDir();
  const std::vector<ImagePair> pairs = WriteInput(dir + "/in.h5", 3);
  ASSERT_EQ(Convert({"convert", dir + "/in.h5", "--to", dir + "/pairs",
                     "--quiet", "--jobs", "2"}),
            0);
  ASSERT_TRUE(fs::exists(dir + "/pairs/p1/cameras.json"));
  ASSERT_TRUE(fs::exists(dir + "/pairs/p1/v0.png"));
  ASSERT_TRUE(fs::exists(dir + "/pairs/p1/v1_depth.exr"));
  ASSERT_EQ(Convert({"convert", dir + "/pairs", "--to", dir + "/out.h5",
                     "--lossless", "--quiet"}),
            0);
  auto out = OpenDataset(dir + "/out.h5");
  ASSERT_EQ(out->PairNames(), (std::vector<std::string>{"p0", "p1", "p2"}));
  for (size_t i = 0; i < pairs.size(); ++i) {
    const ImagePair got = out->ReadPair(i);
    const ImagePair& want = pairs[i];
    for (int v = 0; v < 2; ++v) {
      const Frame& g = v ? got.v1 : got.v0;
      const Frame& w = v ? want.v1 : want.v0;
      EXPECT_EQ(g.image, w.image);  // lossless WebP all the way
      ASSERT_EQ(g.depth.size(), w.depth.size());
      for (size_t k = 0; k < g.depth.size(); ++k) {
        ASSERT_EQ(g.depth.data()[k],
                  HalfToFloat(FloatToHalf(w.depth.data()[k])));
      }
      EXPECT_TRUE(g.camera == w.camera);
      EXPECT_EQ(g.cam_from_world.rotation, w.cam_from_world.rotation);
      EXPECT_EQ(g.cam_from_world.translation, w.cam_from_world.translation);
    }
  }
}

TEST(ConvertCommand, SelectByGlobAndRange) {
  const std::string dir = test::MakeTempDir();
  WriteInput(dir + "/in.h5", 5);
  ASSERT_EQ(Convert({"convert", dir + "/in.h5", "--to", dir + "/g.h5",
                     "--select", "p[13]", "--quiet"}),
            0);
  EXPECT_EQ(Names(dir + "/g.h5"), (std::vector<std::string>{"p1", "p3"}));
  ASSERT_EQ(Convert({"convert", dir + "/in.h5", "--to", dir + "/r.h5",
                     "--select", "2:4", "--quiet"}),
            0);
  EXPECT_EQ(Names(dir + "/r.h5"), (std::vector<std::string>{"p2", "p3"}));
  ASSERT_EQ(Convert({"convert", dir + "/in.h5", "--to", dir + "/t.h5",
                     "--select", "3:", "--quiet"}),
            0);
  EXPECT_EQ(Names(dir + "/t.h5"), (std::vector<std::string>{"p3", "p4"}));
}

TEST(ConvertCommand, ShardsPartitionTheSelection) {
  const std::string dir = test::MakeTempDir();
  WriteInput(dir + "/in.h5", 7);
  std::multiset<std::string> all;
  for (int k = 1; k <= 3; ++k) {
    const std::string out = dir + "/s" + std::to_string(k) + ".h5";
    ASSERT_EQ(Convert({"convert", dir + "/in.h5", "--to", out, "--shard",
                       std::to_string(k) + "/3", "--quiet"}),
              0);
    for (const auto& n : Names(out)) all.insert(n);
  }
  EXPECT_EQ(all, (std::multiset<std::string>{"p0", "p1", "p2", "p3", "p4", "p5",
                                             "p6"}));
  EXPECT_EQ(Names(dir + "/s2.h5"), (std::vector<std::string>{"p1", "p4"}));
}

// Runs convert expecting failure: non-zero, one line on stderr naming `needle`,
// and `dir` unchanged (no output, no temporaries).
void ExpectCleanFailure(const std::string& dir,
                        const std::vector<std::string>& args,
                        const std::string& needle) {
  std::set<std::string> before;
  for (const auto& e : fs::directory_iterator(dir))
    before.insert(e.path().string());
  const test::CommandOutput run = test::RunCommand(args);
  const std::string& err = run.err;
  EXPECT_NE(run.exit_code, 0);
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_NE(err.find(needle), std::string::npos) << err;
  std::set<std::string> after;
  for (const auto& e : fs::directory_iterator(dir))
    after.insert(e.path().string());
  EXPECT_EQ(before, after);
}

TEST(ConvertCommand, BadInputsFailCleanly) {
  const std::string dir = test::MakeTempDir();
  WriteInput(dir + "/in.h5", 4);
  ExpectCleanFailure(dir,
                     {"convert", dir + "/missing.h5", "--to", dir + "/o.h5"},
                     "missing.h5: no such file");
  ExpectCleanFailure(
      dir, {"convert", dir + "/in.h5", "--to", dir + "/o.h5", "--shard", "4/3"},
      "--shard");
  ExpectCleanFailure(
      dir,
      {"convert", dir + "/in.h5", "--to", dir + "/o.h5", "--quality", "200"},
      "quality");
  ExpectCleanFailure(dir,
                     {"convert", dir + "/in.h5", "--to", dir + "/o.h5",
                      "--select", "nothing*"},
                     "matches none");

  // Corrupt the WebP bytes of the third pair's first image: the conversion
  // fails part-way, names the pair, and leaves no output behind.
  std::string bytes;
  {
    std::ifstream in(dir + "/in.h5", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::vector<size_t> riff;
  for (size_t pos = bytes.find("RIFF"); pos != std::string::npos;
       pos = bytes.find("RIFF", pos + 1)) {
    riff.push_back(pos);
  }
  ASSERT_EQ(riff.size(), 8u);  // 4 pairs x 2 views, in writing order
  for (size_t k = 30; k < 80; ++k) bytes[riff[4] + k] ^= 0x5a;
  {
    std::ofstream out(dir + "/bad.h5", std::ios::binary);
    out << bytes;
  }
  ExpectCleanFailure(
      dir, {"convert", dir + "/bad.h5", "--to", dir + "/o_dir", "--quiet"},
      "pair 'p2': v0/image");
  ExpectCleanFailure(dir,
                     {"convert", dir + "/bad.h5", "--to", dir + "/o.h5",
                      "--quiet", "--jobs", "2"},
                     "pair 'p2': v0/image");
  // Not a dataset at all.
  ExpectCleanFailure(dir, {"convert", dir, "--to", dir + "/o.h5"},
                     "not a dataset");
}

TEST(ConvertCommand, RefusesToReplaceAnOutputWithoutForce) {
  const std::string dir = test::MakeTempDir("convert_command");
  WriteInput(dir + "/in.h5", 3);
  for (const std::string& out : {dir + "/o.h5", dir + "/o_dir"}) {
    ASSERT_EQ(Convert({"convert", dir + "/in.h5", "--to", out, "--quiet"}), 0);
    ExpectCleanFailure(
        dir,
        {"convert", dir + "/in.h5", "--to", out, "--select", "p1", "--quiet"},
        "already exists (pass --force to replace it)");
    EXPECT_EQ(Names(out).size(), 3u);
    ASSERT_EQ(Convert({"convert", dir + "/in.h5", "--to", out, "--select", "p1",
                       "--quiet", "--force"}),
              0);
    EXPECT_EQ(Names(out), std::vector<std::string>{"p1"});
  }
  // --force does not make the input its own output.
  ExpectCleanFailure(
      dir, {"convert", dir + "/in.h5", "--to", dir + "/in.h5", "--force"},
      "output is the input");
}

// Many small pairs, so that a signal lands while the output is written.
std::string WriteManyPairs(const std::string& dir) {
  return test::WriteSyntheticFile(dir + "/many.h5", 32, 24, 1, 400);
}

TEST(ConvertCommand, SigtermMidWriteRemovesTheTemporaryAndExits143) {
  const std::string dir = test::MakeTempDir("convert_signal");
  const std::string in = WriteManyPairs(dir);
  const std::string out_dir = dir + "/out";
  fs::create_directory(out_dir);
  for (const std::string& target : {out_dir + "/pairs", out_dir + "/p.h5"}) {
    const test::SignalledRun run = test::RunAndSignalMidWrite(
        {"convert", in, "--to", target, "--jobs", "2", "--quiet"}, out_dir,
        SIGTERM);
    ASSERT_TRUE(run.signalled_mid_write) << target;
    ASSERT_TRUE(WIFEXITED(run.status)) << "signal " << WTERMSIG(run.status);
    EXPECT_EQ(WEXITSTATUS(run.status), 143);
    EXPECT_TRUE(run.entries.empty()) << run.entries.front();
  }
}

TEST(ConvertCommand, TheNextRunRemovesTheTemporaryOfAKilledOne) {
  const std::string dir = test::MakeTempDir("convert_signal");
  const std::string in = WriteManyPairs(dir);
  const std::string out_dir = dir + "/out";
  fs::create_directory(out_dir);
  const test::SignalledRun killed = test::RunAndSignalMidWrite(
      {"convert", in, "--to", out_dir + "/pairs", "--quiet"}, out_dir, SIGKILL);
  ASSERT_TRUE(killed.signalled_mid_write);
  ASSERT_EQ(killed.entries.size(), 1u);  // SIGKILL cannot be handled
  const test::CommandOutput next = test::RunCommand(
      {"convert", in, "--to", out_dir + "/p.h5", "--select", "0:2", "--quiet"});
  ASSERT_EQ(next.exit_code, 0) << next.err;
  EXPECT_NE(next.err.find("removed " + out_dir + "/" + killed.entries[0]),
            std::string::npos)
      << next.err;
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(out_dir))
    left.push_back(e.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"p.h5"});
}

TEST(ConvertCommand, CallableWithOptions) {
  const std::string dir = test::MakeTempDir("convert_command");
  ConvertCommandOptions options;
  options.input = test::WriteSyntheticFile(dir + "/s.h5", 32, 24, 1, 3);
  options.output = dir + "/pairs";
  options.select = "1:";
  options.quiet = true;
  ConvertCommand(options);
  const auto in = OpenDataset(options.input);
  EXPECT_EQ(Names(options.output),
            (std::vector<std::string>{in->PairNames()[1], in->PairNames()[2]}));
}

TEST(ConvertCommandOptions, CheckRefusesBadValues) {
  ConvertCommandOptions options;
  options.input = "in.h5";
  options.output = "out.h5";
  EXPECT_NO_THROW(options.Check());
  ConvertCommandOptions bad = options;
  bad.output = "";
  test::ExpectRefused(bad, "--to");
  bad = options;
  bad.shard = "0/2";
  test::ExpectRefused(bad, "--shard");
  bad = options;
  bad.jobs = 0;
  test::ExpectRefused(bad, "--jobs");
  bad = options;
  bad.write.webp_quality = 101;
  test::ExpectRefused(bad, "--quality");
  bad = options;
  bad.dataset.tum_stride = -1;
  test::ExpectRefused(bad, "--tum-stride");
}

}  // namespace
}  // namespace regnet
