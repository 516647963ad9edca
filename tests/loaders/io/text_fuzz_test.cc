// Fuzz-style robustness of the text inputs: the TUM sequence files (rgb.txt,
// depth.txt, groundtruth.txt) and a plain directory's cameras.json are mutated
// at least 1000 times each (bytes flipped, inserted, deleted, lines repeated or
// cut); every open and read must either succeed or throw regnet::Error --
// never crash or throw anything else. Labelled "fuzz" (scripts/test.sh runs
// it under AddressSanitizer and UndefinedBehaviorSanitizer).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>

#include "core/util/check.h"
#include "loaders/io/dataset.h"
#include "loaders/io/directory_dataset.h"
#include "loaders/io/tum_dataset.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

namespace fs = std::filesystem;

constexpr int kMutations = 1000;

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// One mutation of `text`: characters that matter to the parsers are favoured.
std::string Mutate(const std::string& text, std::mt19937* rng) {
  static const std::string kChars = "0123456789.-+e \n\t#,:[]{}\"nullNaNinf";
  std::string s = text;
  std::uniform_int_distribution<int> kind(0, 6);
  auto pos = [&](size_t n) {
    return std::uniform_int_distribution<size_t>(0, n == 0 ? 0 : n - 1)(*rng);
  };
  auto pick = [&] { return kChars[pos(kChars.size())]; };
  const int edits = 1 + static_cast<int>(pos(4));
  for (int e = 0; e < edits && !s.empty(); ++e) {
    const size_t at = pos(s.size());
    switch (kind(*rng)) {
      case 0:
        s[at] = pick();
        break;
      case 1:
        s.insert(at, 1, pick());
        break;
      case 2:
        s.erase(at, 1 + pos(8));
        break;
      case 3:
        s[at] = static_cast<char>(s[at] ^ (1 << pos(8)));
        break;
      case 4:
        s = s.substr(0, at);
        break;
      case 5: {  // repeat a line
        const size_t b = s.rfind('\n', at), n = s.find('\n', at);
        const size_t from = b == std::string::npos ? 0 : b + 1;
        if (n != std::string::npos)
          s.insert(n + 1, s.substr(from, n - from + 1));
        break;
      }
      default:
        s.insert(at, std::string(1 + pos(40), pick()));
        break;
    }
  }
  return s;
}

// Opens and reads every pair; 0 = read fine, 1 = clean regnet::Error, 2 =
// another exception (a defect).
int ReadEverything(const std::string& path) {
  try {
    const auto data = OpenDataset(path);
    for (size_t i = 0; i < data->PairNames().size(); ++i) data->ReadPair(i);
    return 0;
  } catch (const Error&) {
    return 1;
  } catch (...) {
    return 2;
  }
}

void WritePng(const fs::path& path, int type, int value) {
  cv::Mat m(6, 8, type, cv::Scalar::all(value));
  ASSERT_TRUE(cv::imwrite(path.string(), m));
}

// A TUM sequence of three frames with depth and ground truth.
std::string TumSequence() {
  const fs::path dir =
      fs::path(test::MakeTempDir("tum_fuzz")) / "rgbd_dataset_freiburg1_fuzz";
  fs::create_directories(dir / "rgb");
  fs::create_directories(dir / "depth");
  std::string rgb = "# color images\n", depth = "# depth maps\n";
  for (int i = 0; i < 3; ++i) {
    const std::string t = "1.0" + std::to_string(i) + "0000";
    WritePng(dir / ("rgb/" + t + ".png"), CV_8UC3, 50 + 40 * i);
    WritePng(dir / ("depth/" + t + ".png"), CV_16UC1, 5000 + 100 * i);
    rgb += t + " rgb/" + t + ".png\n";
    depth += t + " depth/" + t + ".png\n";
  }
  WriteText(dir / "rgb.txt", rgb);
  WriteText(dir / "depth.txt", depth);
  WriteText(dir / "groundtruth.txt",
            "# timestamp tx ty tz qx qy qz qw\n0.5 0 0 0 0 0 0 1\n"
            "1.5 0.1 0.2 0.3 0 0.1 0 0.995\n");
  return dir.string();
}

TEST(TextFuzz, MutatedTumFilesFailCleanly) {
  const std::string dir = TumSequence();
  ASSERT_EQ(ReadEverything(dir), 0);
  std::mt19937 rng(17);
  int counts[3] = {0, 0, 0};
  for (const char* name : {"rgb.txt", "depth.txt", "groundtruth.txt"}) {
    const fs::path file = fs::path(dir) / name;
    const std::string original = ReadText(file);
    for (int i = 0; i < kMutations; ++i) {
      const std::string mutated = Mutate(original, &rng);
      WriteText(file, mutated);
      const int r = ReadEverything(dir);
      ++counts[r];
      ASSERT_NE(r, 2) << name << " mutated to:\n" << mutated;
    }
    WriteText(file, original);
  }
  // Both outcomes occur: the mutations reach past the first check.
  EXPECT_GT(counts[0], 0);
  EXPECT_GT(counts[1], 0);
}

TEST(TextFuzz, MutatedCamerasJsonFailsCleanly) {
  const std::string dir = test::MakeTempDir("cameras_fuzz") + "/pairs";
  ImagePair pair;
  pair.name = "p";
  for (Frame* f : {&pair.v0, &pair.v1}) {
    f->image = ImageRgb8(8, 6, 3, 90);
    f->depth = ImageF(8, 6, 1, 2.0f);
    f->camera.fx = f->camera.fy = 10;
    f->camera.cx = 4;
    f->camera.cy = 3;
  }
  pair.v1.cam_from_world.translation.x() = 0.1;
  auto writer = CreateDirectoryWriter(dir);
  writer->Write(pair);
  writer->Commit();
  ASSERT_EQ(ReadEverything(dir), 0);
  const fs::path file = fs::path(dir) / "p" / "cameras.json";
  const std::string original = ReadText(file);
  std::mt19937 rng(23);
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < kMutations; ++i) {
    const std::string mutated = Mutate(original, &rng);
    WriteText(file, mutated);
    const int r = ReadEverything(dir);
    ++counts[r];
    ASSERT_NE(r, 2) << "cameras.json mutated to:\n" << mutated;
  }
  EXPECT_GT(counts[0], 0);
  EXPECT_GT(counts[1], 0);
}

}  // namespace
}  // namespace regnet
