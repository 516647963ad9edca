#include "loaders/io/directory_dataset.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/util/check.h"
#include "core/util/file_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {
namespace fs = std::filesystem;

template <typename F>
void ExpectError(F f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "expected regnet::Error";
  } catch (const Error& e) {
    for (const std::string& p : parts) {
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos)
          << "message '" << e.what() << "' lacks '" << p << "'";
    }
  }
}

// A view with random bytes, random depth (some 0) and a camera made of doubles
// that have no short decimal form.
Frame RandomFrame(std::mt19937* rng, int w, int h) {
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Frame f;
  f.image = ImageRgb8(w, h, 3);
  for (uint8_t& b : f.image.vector()) b = static_cast<uint8_t>(byte(*rng));
  f.depth = ImageF(w, h, 1);
  for (float& d : f.depth.vector()) {
    d = byte(*rng) < 40 ? 0.0f : static_cast<float>(3.0 + 2.9 * unit(*rng));
  }
  f.camera.fx = 500.0 + unit(*rng);
  f.camera.fy = 480.0 + unit(*rng) / 3.0;
  f.camera.cx = w / 2.0 + unit(*rng) * 1e-7;
  f.camera.cy = h / 2.0 + std::sqrt(2.0);
  f.camera.skew = unit(*rng) * 1e-3;
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(unit(*rng), unit(*rng), unit(*rng), unit(*rng))
          .normalized();
  f.cam_from_world = Rigid3d(
      q.toRotationMatrix(),
      Eigen::Vector3d(unit(*rng), 1e-300 * unit(*rng), M_PI * unit(*rng)));
  return f;
}

ImagePair RandomPair(std::mt19937* rng, const std::string& name, int w = 7,
                     int h = 5) {
  ImagePair p;
  p.name = name;
  p.v0 = RandomFrame(rng, w, h);
  p.v1 = RandomFrame(rng, w, h);
  return p;
}

void ExpectFramesEqual(const Frame& a, const Frame& b) {
  EXPECT_TRUE(a.image == b.image);
  ASSERT_EQ(a.depth.width(), b.depth.width());
  ASSERT_EQ(a.depth.height(), b.depth.height());
  EXPECT_EQ(std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * 4), 0);
  EXPECT_TRUE(a.camera == b.camera);
  EXPECT_TRUE(a.cam_from_world.rotation == b.cam_from_world.rotation)
      << a.cam_from_world.rotation - b.cam_from_world.rotation;
  EXPECT_TRUE(a.cam_from_world.translation == b.cam_from_world.translation);
}

// Writes `pairs` to a fresh directory and returns its path.
std::string WritePairs(const std::vector<ImagePair>& pairs) {
  const std::string dir = test::MakeTempDir("dirds") + "/out";
  auto writer = CreateDirectoryWriter(dir);
  for (const ImagePair& p : pairs) writer->Write(p);
  writer->Commit();
  return dir;
}

// Names in the parent of `dir` (to see leftover temporaries).
std::vector<std::string> Siblings(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(fs::path(dir).parent_path())) {
    names.push_back(e.path().filename().string());
  }
  return names;
}

TEST(PairNameEscaping, SafeAndInvertible) {
  EXPECT_EQ(EscapePairName("group/1"), "group%2F1");
  EXPECT_EQ(EscapePairName("a_b-c.d9"), "a_b-c.d9");
  EXPECT_EQ(EscapePairName("."), "%2E");
  EXPECT_EQ(EscapePairName(".."), "%2E.");
  EXPECT_EQ(EscapePairName("50%"), "50%25");
  EXPECT_EQ(EscapePairName("a b"), "a%20b");
  EXPECT_EQ(UnescapePairName("group%2F1"), "group/1");
  EXPECT_EQ(UnescapePairName("group%2f1"), "group/1");
  EXPECT_EQ(UnescapePairName("100%zz%4"), "100%zz%4");  // not escapes: kept
  ExpectError([] { EscapePairName(""); }, {"empty pair name"});

  std::mt19937 rng(3);
  std::uniform_int_distribution<int> byte(0, 255), len(1, 12);
  for (int i = 0; i < 500; ++i) {
    std::string s(len(rng), ' ');
    for (char& c : s) c = static_cast<char>(byte(rng));
    const std::string e = EscapePairName(s);
    EXPECT_EQ(e.find('/'), std::string::npos);
    EXPECT_NE(e[0], '.');
    EXPECT_EQ(e.find('\0'), std::string::npos);
    EXPECT_EQ(UnescapePairName(e), s);
  }
}

TEST(DirectoryDataset, RoundTripIsExact) {
  std::mt19937 rng(7);
  std::vector<ImagePair> pairs = {
      RandomPair(&rng, "sun3d/1"), RandomPair(&rng, "sun3d/0"),
      RandomPair(&rng, ".hidden name%"), RandomPair(&rng, "b", 3, 9)};
  pairs[0].v0.depth.at(1, 1) = std::numeric_limits<float>::quiet_NaN();
  pairs[0].v0.depth.at(2, 1) = std::numeric_limits<float>::infinity();
  pairs[0].v0.depth.at(3, 1) = 1e-30f;
  const std::string dir = WritePairs(pairs);
  EXPECT_TRUE(fs::is_directory(dir + "/sun3d%2F1"));
  EXPECT_TRUE(fs::is_regular_file(dir + "/sun3d%2F1/v0_depth.png"));
  EXPECT_TRUE(fs::is_directory(dir + "/%2Ehidden%20name%25"));

  const auto ds = OpenDirectoryDataset(dir);
  EXPECT_EQ(ds->path(), dir);
  ASSERT_EQ(ds->NumPairs(), 4u);
  // Byte order of the pair names.
  EXPECT_EQ(ds->PairNames(), (std::vector<std::string>{".hidden name%", "b",
                                                       "sun3d/0", "sun3d/1"}));
  // NaN and inf are written as 0 (invalid).
  pairs[0].v0.depth.at(1, 1) = 0.0f;
  pairs[0].v0.depth.at(2, 1) = 0.0f;
  for (const ImagePair& want : pairs) {
    const ImagePair got = ds->ReadPair(ds->IndexOf(want.name));
    EXPECT_EQ(got.name, want.name);
    ExpectFramesEqual(got.v0, want.v0);
    ExpectFramesEqual(got.v1, want.v1);
  }
  ExpectError([&] { ds->ReadPair(4); }, {"out of range"});
}

TEST(DirectoryDataset, CamerasJsonLayout) {
  std::mt19937 rng(1);
  const ImagePair pair = RandomPair(&rng, "p");
  const std::string dir = WritePairs({pair});
  std::ifstream in(dir + "/p/cameras.json");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  // K's first row is fx, skew, cx; R and t cam_from_world; cam1_from_cam0
  // derived.
  for (const char* key :
       {"\"v0\"", "\"v1\"", "\"K\"", "\"R\"", "\"t\"", "\"cam1_from_cam0\""}) {
    EXPECT_NE(text.find(key), std::string::npos) << key;
  }
  const auto ds = OpenDirectoryDataset(dir);
  // One line per matrix row.
  EXPECT_NE(text.find("\"R\": [["), std::string::npos) << text;
  const ImagePair got = ds->ReadPair(0);
  const Rigid3d rel = got.cam1_from_cam0();
  const Rigid3d want = pair.cam1_from_cam0();
  EXPECT_TRUE(rel.rotation == want.rotation);
  EXPECT_EQ(got.v0.camera.skew, pair.v0.camera.skew);
}

TEST(DirectoryDataset, DepthPngIsMillimetresAndAFallback) {
  std::mt19937 rng(2);
  ImagePair pair = RandomPair(&rng, "p");
  pair.v0.depth.at(0, 0) = 1.2345f;
  pair.v0.depth.at(1, 0) = 70.0f;  // beyond uint16 millimetres: stored as 0
  pair.v0.depth.at(2, 0) = 0.0f;
  const std::string dir = WritePairs({pair});
  const cv::Mat mm = cv::imread(dir + "/p/v0_depth.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(mm.type(), CV_16UC1);
  EXPECT_EQ(mm.at<uint16_t>(0, 0), 1235);
  EXPECT_EQ(mm.at<uint16_t>(0, 1), 0);
  EXPECT_EQ(mm.at<uint16_t>(0, 2), 0);

  // Without the EXR the reader falls back to the PNG (millimetre precision).
  fs::remove(dir + "/p/v0_depth.exr");
  const ImagePair got = OpenDirectoryDataset(dir)->ReadPair(0);
  EXPECT_FLOAT_EQ(got.v0.depth.at(0, 0), 1.235f);
  for (int y = 0; y < 5; ++y) {
    for (int x = 3; x < 7; ++x) {
      EXPECT_NEAR(got.v0.depth.at(x, y), pair.v0.depth.at(x, y), 0.0005 + 1e-6);
    }
  }
  fs::remove(dir + "/p/v0_depth.png");
  ExpectError([&] { OpenDirectoryDataset(dir)->ReadPair(0); },
              {"p/v0_depth.exr", "missing"});
}

TEST(DirectoryDataset, ViewWithoutDepthIsWrittenInvalid) {
  std::mt19937 rng(4);
  ImagePair pair = RandomPair(&rng, "p");
  pair.v1.depth = ImageF();
  const ImagePair got = OpenDirectoryDataset(WritePairs({pair}))->ReadPair(0);
  ASSERT_EQ(got.v1.depth.width(), 7);
  ASSERT_EQ(got.v1.depth.height(), 5);
  for (float d : got.v1.depth.vector()) EXPECT_EQ(d, 0.0f);
}

TEST(DirectoryWriter, NothingHalfWritten) {
  std::mt19937 rng(5);
  const std::string parent = test::MakeTempDir("dirw");
  const std::string dir = parent + "/out";
  {
    auto writer = CreateDirectoryWriter(dir);
    writer->Write(RandomPair(&rng, "a"));
    EXPECT_FALSE(fs::exists(dir));  // not before Commit
  }                                 // destroyed uncommitted
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_TRUE(Siblings(dir).empty());

  // A failed Write leaves no partial pair; the writer carries on.
  auto writer = CreateDirectoryWriter(dir + "/");
  ImagePair bad = RandomPair(&rng, "bad");
  bad.v1.depth = ImageF(3, 3, 1);
  ExpectError([&] { writer->Write(bad); }, {"pair 'bad' v1", "3x3x1", "7x5"});
  ImagePair nan_camera = RandomPair(&rng, "nan");
  nan_camera.v0.camera.fx = std::nan("");
  ExpectError([&] { writer->Write(nan_camera); },
              {"pair 'nan' v0 K", "finite"});
  writer->Write(RandomPair(&rng, "good"));
  ExpectError([&] { writer->Write(RandomPair(&rng, "good")); },
              {"written twice"});
  writer->Commit();
  EXPECT_EQ(Siblings(dir), std::vector<std::string>{"out"});
  std::vector<std::string> entries;
  for (const auto& e : fs::directory_iterator(dir)) {
    entries.push_back(e.path().filename().string());
  }
  EXPECT_EQ(entries, std::vector<std::string>{"good"});
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir + "/good")) {
    files.push_back(e.path().filename().string());
  }
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{
                       "cameras.json", "v0.png", "v0_depth.exr", "v0_depth.png",
                       "v1.png", "v1_depth.exr", "v1_depth.png"}));
  ExpectError([&] { writer->Write(RandomPair(&rng, "late")); },
              {"after Commit"});

  // An existing non-empty target is refused up front; an empty one is fine.
  ExpectError([&] { CreateDirectoryWriter(dir); }, {dir, "already exists"});
  const std::string empty = parent + "/empty";
  fs::create_directory(empty);
  auto w2 = CreateDirectoryWriter(empty);
  w2->Write(RandomPair(&rng, "x"));
  w2->Commit();
  EXPECT_EQ(OpenDirectoryDataset(empty)->NumPairs(), 1u);
}

// Writing the same pair twice gives the same bytes in every file (no
// timestamps), so converted datasets can be compared and cached by content.
TEST(DirectoryWriter, SamePairGivesIdenticalFiles) {
  std::mt19937 rng(3);
  const ImagePair pair = RandomPair(&rng, "sun3d/2");
  const std::string a = WritePairs({pair});
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  const std::string b = WritePairs({pair});
  auto bytes = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    EXPECT_EQ(bytes(e.path()), bytes(fs::path(b) / rel)) << rel;
    ++files;
  }
  EXPECT_GE(files, 5);  // images, depth EXR and PNG per view, cameras.json
}

TEST(DirectoryWriter, WriteIsThreadSafe) {
  const std::string dir = test::MakeTempDir("dirw") + "/out";
  auto writer = CreateDirectoryWriter(dir);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      std::mt19937 rng(100 + t);
      for (int i = 0; i < 4; ++i) {
        writer->Write(RandomPair(
            &rng, "g" + std::to_string(t) + "/" + std::to_string(i)));
      }
    });
  }
  for (auto& t : threads) t.join();
  writer->Commit();
  const auto ds = OpenDirectoryDataset(dir);
  ASSERT_EQ(ds->NumPairs(), 16u);
  std::mt19937 rng(102);
  RandomPair(&rng, "");
  const ImagePair want = RandomPair(&rng, "g2/1");
  const ImagePair got = ds->ReadPair(ds->IndexOf("g2/1"));
  ExpectFramesEqual(got.v0, want.v0);
}

// A valid one-pair directory to break.
std::string ValidDir() {
  std::mt19937 rng(9);
  return WritePairs({RandomPair(&rng, "p")});
}

void Overwrite(const std::string& path, const std::string& content) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << content;
}

void WriteExr(const std::string& path, int w, int h, int channels) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out);
  OIIO::ImageSpec spec(w, h, channels, OIIO::TypeDesc::FLOAT);
  ASSERT_TRUE(out->open(path, spec));
  std::vector<float> data(static_cast<size_t>(w) * h * channels, 1.0f);
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, data.data()));
  ASSERT_TRUE(out->close());
}

TEST(DirectoryDataset, BadInputNamesTheFile) {
  ExpectError([] { OpenDirectoryDataset("/nonexistent/dir"); },
              {"/nonexistent/dir", "not a directory"});
  const std::string empty = test::MakeTempDir("dirbad");
  ExpectError([&] { OpenDirectoryDataset(empty); },
              {"no pairs", "cameras.json"});

  {
    const std::string dir = ValidDir();
    fs::remove(dir + "/p/v1.png");
    ExpectError([&] { OpenDirectoryDataset(dir)->ReadPair(0); },
                {"p/v1.png", "missing"});
  }
  {
    const std::string dir = ValidDir();
    Overwrite(dir + "/p/v0.png", "\x89PNG\r\n\x1a\n garbage");
    ExpectError([&] { OpenDirectoryDataset(dir)->ReadPair(0); },
                {"p/v0.png", "cannot read"});
  }
  {
    const std::string dir = ValidDir();
    Overwrite(dir + "/p/cameras.json", "{\"v0\": {\"K\": [[1, 0");
    ExpectError([&] { OpenDirectoryDataset(dir)->ReadPair(0); },
                {"p/cameras.json", "not valid JSON"});
  }
  {
    const std::string dir = ValidDir();
    Overwrite(dir + "/p/cameras.json", "{\"v0\": {}}");
    ExpectError([&] { OpenDirectoryDataset(dir)->ReadPair(0); },
                {"p/cameras.json", "v0", "missing \"K\""});
  }
  const std::string identity = "[[1,0,0],[0,1,0],[0,0,1]]";
  const std::string k = "[[500,0,3.5],[0,500,2.5],[0,0,1]]";
  const auto cameras = [&](const std::string& k0, const std::string& r0,
                           const std::string& extra) {
    return "{\"v0\": {\"K\": " + k0 + ", \"R\": " + r0 + ", \"t\": [0,0,0]}," +
           "\"v1\": {\"K\": " + k + ", \"R\": " + identity +
           ", \"t\": [1,0,0]}" + extra + "}";
  };
  {
    // Hand-written, integers, no cam1_from_cam0: accepted.
    const std::string dir = ValidDir();
    Overwrite(dir + "/p/cameras.json", cameras(k, identity, ""));
    const ImagePair p = OpenDirectoryDataset(dir)->ReadPair(0);
    EXPECT_EQ(p.v0.camera.fx, 500.0);
    EXPECT_EQ(p.v0.camera.cx, 3.5);
    EXPECT_TRUE(p.cam1_from_cam0().translation == Eigen::Vector3d(1, 0, 0));
  }
  {
    const std::string dir = ValidDir();
    Overwrite(dir + "/p/cameras.json",
              cameras(k, "[[1,0,0],[0,1,0],[0,0,2]]", ""));
    ExpectError([&] { OpenDirectoryDataset(dir)->ReadPair(0); },
                {"p/cameras.json", "v0.R", "rotation"});
  }
  {
    // Rounded like DeMoN's rgbd_dev.h5 rotations (|R R^T - I| ~ 3e-4):
    // accepted.
    const std::string dir = ValidDir();
    Overwrite(dir + "/p/cameras.json",
              cameras(k, "[[1.0002,0,0],[0,1,0],[0,0.0001,1]]", ""));
    EXPECT_EQ(
        OpenDirectoryDataset(dir)->ReadPair(0).v0.cam_from_world.rotation(0, 0),
        1.0002);
  }
  {
    const std::string dir = ValidDir();
    Overwrite(dir + "/p/cameras.json",
              cameras("[[500,0,3.5],[1,500,2.5],[0,0,1]]", identity, ""));
    ExpectError([&] { OpenDirectoryDataset(dir)->ReadPair(0); },
                {"p/cameras.json", "v0.K"});
  }
  {
    const std::string dir = ValidDir();
    Overwrite(dir + "/p/cameras.json",
              cameras(k, identity,
                      ", \"cam1_from_cam0\": {\"R\": " + identity +
                          ", \"t\": [2,0,0]}"));
    ExpectError([&] { OpenDirectoryDataset(dir)->ReadPair(0); },
                {"p/cameras.json", "cam1_from_cam0 disagrees"});
  }
  {
    const std::string dir = ValidDir();
    Overwrite(dir + "/p/cameras.json", cameras(k, "[[1,0,0],[0,1,0]]", ""));
    ExpectError([&] { OpenDirectoryDataset(dir)->ReadPair(0); },
                {"p/cameras.json", "v0.R", "3x3"});
  }
  {
    const std::string dir = ValidDir();
    WriteExr(dir + "/p/v0_depth.exr", 7, 5, 3);
    ExpectError([&] { OpenDirectoryDataset(dir)->ReadPair(0); },
                {"p/v0_depth.exr", "expected 1 channel", "got 3"});
  }
  {
    const std::string dir = ValidDir();
    WriteExr(dir + "/p/v1_depth.exr", 6, 5, 1);
    ExpectError([&] { OpenDirectoryDataset(dir)->ReadPair(0); },
                {"p/v1_depth.exr", "6x5", "7x5"});
  }
  {
    const std::string dir = ValidDir();
    const std::string bytes = ReadFile(dir + "/p/v1_depth.exr");
    Overwrite(dir + "/p/v1_depth.exr", bytes.substr(0, bytes.size() / 2));
    ExpectError([&] { OpenDirectoryDataset(dir)->ReadPair(0); },
                {"p/v1_depth.exr"});
  }
  {
    const std::string dir = ValidDir();
    cv::Mat small(4, 4, CV_8UC3, cv::Scalar(1, 2, 3));
    ASSERT_TRUE(cv::imwrite(dir + "/p/v1.png", small));
    ExpectError([&] { OpenDirectoryDataset(dir)->ReadPair(0); },
                {"p/v1_depth.exr", "7x5", "4x4"});
  }
  {
    // Two subdirectories naming the same pair.
    const std::string dir = ValidDir();
    fs::copy(dir + "/p", dir + "/%70", fs::copy_options::recursive);
    ExpectError([&] { OpenDirectoryDataset(dir); }, {"both name pair 'p'"});
  }
}

}  // namespace
}  // namespace regnet
