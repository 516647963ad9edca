#include "loaders/io/tum_dataset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/util/check.h"
#include "tests/test_util.h"

namespace regnet {
namespace {
namespace fs = std::filesystem;

constexpr int kWidth = 8;
constexpr int kHeight = 6;

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

// A colour PNG whose pixel (x, y) is RGB (r, 10 + x, 20 + y).
void WriteColour(const fs::path& path, int r) {
  cv::Mat bgr(kHeight, kWidth, CV_8UC3);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(20 + y, 10 + x, r);  // B, G, R
    }
  }
  ASSERT_TRUE(cv::imwrite(path.string(), bgr));
}

// A depth PNG with every pixel `value`, except pixel (0, 0) which is 0
// (invalid).
void WriteDepth(const fs::path& path, uint16_t value, int w = kWidth,
                int h = kHeight) {
  cv::Mat d(h, w, CV_16UC1, cv::Scalar(value));
  d.at<uint16_t>(0, 0) = 0;
  ASSERT_TRUE(cv::imwrite(path.string(), d));
}

// A synthetic sequence directory; the name decides the default camera.
struct Sequence {
  fs::path dir;
  std::string rgb_txt, depth_txt, gt_txt;

  explicit Sequence(const std::string& name = "rgbd_dataset_freiburg1_test") {
    dir = fs::path(test::MakeTempDir("tum")) / name;
    fs::create_directories(dir / "rgb");
    fs::create_directories(dir / "depth");
    rgb_txt = "# color images\n# timestamp filename\n";
    depth_txt = "# depth maps\n# timestamp filename\n";
    gt_txt = "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
  }
  void AddRgb(const std::string& stamp, int r) {
    const std::string file = "rgb/" + stamp + ".png";
    WriteColour(dir / file, r);
    rgb_txt += stamp + " " + file + "\n";
  }
  void AddDepth(const std::string& stamp, uint16_t value) {
    const std::string file = "depth/" + stamp + ".png";
    WriteDepth(dir / file, value);
    depth_txt += stamp + " " + file + "\n";
  }
  void AddPose(const std::string& line) { gt_txt += line + "\n"; }
  std::string Write() const {
    WriteText(dir / "rgb.txt", rgb_txt);
    WriteText(dir / "depth.txt", depth_txt);
    WriteText(dir / "groundtruth.txt", gt_txt);
    return dir.string();
  }
};

// Identity-rotation poses covering [0.5, 2.0].
Sequence StandardSequence() {
  Sequence s;
  s.AddRgb("1.000000", 100);
  s.AddRgb("1.033000", 101);
  s.AddRgb("1.066000", 102);
  s.AddRgb("1.100000", 103);
  s.AddDepth("0.990000", 5000);  // 10 ms before frame 0: 1 m
  s.AddDepth("1.045000",
             10000);  // 12 ms after frame 1: 2 m; 21 ms before frame 2
  s.AddDepth("1.090000",
             15000);  // 24 ms after frame 2; 10 ms before frame 3: 3 m
  s.AddPose("0.5 0 0 0 0 0 0 1");
  s.AddPose("2.0 1.5 0 0 0 0 0 1");
  return s;
}

// Runs `f`, expecting a regnet::Error whose message contains every string in
// `parts`.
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

TEST(TumDataset, AssociatesNearestDepthWithin20ms) {
  const std::string dir = StandardSequence().Write();
  const auto ds = OpenTumDataset(dir);
  ASSERT_EQ(ds->NumPairs(), 3u);
  EXPECT_EQ(ds->PairNames()[0], "1.000000_1.033000");
  EXPECT_EQ(ds->PairNames()[2], "1.066000_1.100000");
  const ImagePair p01 = ds->ReadPair(0);
  const ImagePair p23 = ds->ReadPair(2);
  EXPECT_EQ(p01.name, "1.000000_1.033000");
  EXPECT_FLOAT_EQ(p01.v0.depth.at(3, 2), 1.0f);
  EXPECT_FLOAT_EQ(p01.v1.depth.at(3, 2), 2.0f);
  EXPECT_FLOAT_EQ(p23.v1.depth.at(3, 2), 3.0f);
  EXPECT_EQ(p01.v0.depth.at(0, 0), 0.0f);  // stored 0 stays invalid
  // Frame 2 has no depth within 20 ms: all invalid, image sized.
  const Frame& f2 = p23.v0;
  ASSERT_EQ(f2.depth.width(), kWidth);
  ASSERT_EQ(f2.depth.height(), kHeight);
  for (float d : f2.depth.vector()) ASSERT_EQ(d, 0.0f);
}

TEST(TumDataset, DepthIsValueOver5000) {
  Sequence s = StandardSequence();
  s.depth_txt = "# depth\n";
  s.AddDepth("1.000000", 12345);
  const auto ds = OpenTumDataset(s.Write());
  EXPECT_FLOAT_EQ(ds->ReadPair(0).v0.depth.at(5, 5), 12345.0f / 5000.0f);
}

TEST(TumDataset, ImagesAreRgb) {
  const auto ds = OpenTumDataset(StandardSequence().Write());
  const ImagePair p = ds->ReadPair(1);
  ASSERT_EQ(p.v0.image.channels(), 3);
  EXPECT_EQ(p.v0.image.at(4, 3, 0), 101);  // R
  EXPECT_EQ(p.v0.image.at(4, 3, 1), 14);   // G
  EXPECT_EQ(p.v0.image.at(4, 3, 2), 23);   // B
  EXPECT_EQ(p.v1.image.at(0, 0, 0), 102);
}

TEST(TumDataset, InterpolatesPoseLinearlyAndBySlerp) {
  Sequence s;
  s.AddRgb("1.0", 1);
  s.AddRgb("1.2", 2);
  s.AddRgb("1.5", 3);
  // 0 deg about z at t = 0.9, 90 deg about z at t = 1.2, 180 deg at t = 1.8;
  // the last is written as -q to check that slerp takes the short arc.
  const double h = std::sqrt(0.5);
  s.AddPose("0.9 0 0 0 0 0 0 1");
  s.AddPose("1.2 3 0 -3 0 0 " + std::to_string(h) + " " + std::to_string(h));
  s.AddPose("1.8 3 6 -3 0 0 -1 0");
  const auto ds = OpenTumDataset(s.Write());
  ASSERT_EQ(ds->NumPairs(), 2u);
  const ImagePair p0 = ds->ReadPair(0);
  const ImagePair p1 = ds->ReadPair(1);

  // t = 1.0: a third of the way from 0.9 to 1.2: 30 deg, translation (1, 0,
  // -1).
  const Rigid3d w0 = p0.v0.cam_from_world.Inverse();
  EXPECT_NEAR((w0.translation - Eigen::Vector3d(1, 0, -1)).norm(), 0, 1e-9);
  const double a = M_PI / 6;
  Eigen::Matrix3d rz30;
  rz30 << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  EXPECT_NEAR((w0.rotation - rz30).norm(), 0, 1e-9);

  // t = 1.2 hits a sample: 90 deg about z (x -> y), translation (3, 0, -3).
  const Rigid3d w1 = p0.v1.cam_from_world.Inverse();
  EXPECT_NEAR(
      (w1 * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(3, 1, -3)).norm(), 0,
      1e-6);

  // t = 1.5: half way from 90 to 180 deg = 135 deg (the long arc through -q
  // would give 90 - 135 = -45 deg); translation (3, 3, -3).
  const Rigid3d w2 = p1.v1.cam_from_world.Inverse();
  EXPECT_NEAR((w2.translation - Eigen::Vector3d(3, 3, -3)).norm(), 0, 1e-9);
  const Eigen::Vector3d x = w2.rotation * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR(std::atan2(x.y(), x.x()), 3 * M_PI / 4, 1e-9);
  EXPECT_NEAR(
      (w2.rotation * w2.rotation.transpose() - Eigen::Matrix3d::Identity())
          .norm(),
      0, 1e-12);
}

TEST(TumDataset, DropsFramesOutsideGroundTruthSpan) {
  Sequence s = StandardSequence();
  s.gt_txt = "# gt\n1.01 0 0 0 0 0 0 1\n1.08 0 0 0 0 0 0 1\n";
  const std::string dir = s.Write();
  const auto ds = OpenTumDataset(dir);  // frames 1.000 and 1.100 dropped
  ASSERT_EQ(ds->NumPairs(), 1u);
  EXPECT_EQ(ds->PairNames()[0], "1.033000_1.066000");

  DatasetOptions explicit_pair;
  explicit_pair.tum_pairs = "1.0:1.033";
  ExpectError([&] { OpenTumDataset(dir, explicit_pair); },
              {"groundtruth.txt", "1.000000", "outside"});

  DatasetOptions stride;
  stride.tum_stride = 2;
  ExpectError([&] { OpenTumDataset(dir, stride); }, {"stride 2", "no pairs"});
}

TEST(TumDataset, StrideAndExplicitPairs) {
  const std::string dir = StandardSequence().Write();
  DatasetOptions stride;
  stride.tum_stride = 2;
  const auto ds2 = OpenTumDataset(dir, stride);
  ASSERT_EQ(ds2->NumPairs(), 2u);
  EXPECT_EQ(ds2->PairNames()[1], "1.033000_1.100000");

  DatasetOptions pairs;
  pairs.tum_pairs = "1.1:1.0, 1.033000:1.066";
  const auto dsp = OpenTumDataset(dir, pairs);
  ASSERT_EQ(dsp->NumPairs(), 2u);
  EXPECT_EQ(dsp->PairNames()[0], "1.100000_1.000000");
  EXPECT_EQ(dsp->PairNames()[1], "1.033000_1.066000");
  const ImagePair p = dsp->ReadPair(0);
  EXPECT_EQ(p.v0.image.at(0, 0, 0), 103);
  EXPECT_EQ(p.v1.image.at(0, 0, 0), 100);
  // The camera moves along x at 1 m/s; v0 is 0.1 s later than v1 (identity
  // rotation), so v0's origin lies 0.1 m along x in v1's frame.
  EXPECT_NEAR(p.cam1_from_cam0().translation.x(), 0.1, 1e-9);
  EXPECT_EQ(dsp->IndexOf("1.033000_1.066000"), 1u);

  pairs.tum_pairs = "1.0:1.05";
  ExpectError([&] { OpenTumDataset(dir, pairs); },
              {"rgb.txt", "no rgb frame at timestamp 1.05"});
  pairs.tum_pairs = "1.0-1.033";
  ExpectError([&] { OpenTumDataset(dir, pairs); }, {"expected 't0:t1'"});
  pairs.tum_pairs = "1.0:x";
  ExpectError([&] { OpenTumDataset(dir, pairs); },
              {"expected 't0:t1'", "1.0:x"});
  pairs.tum_pairs = "1.0:1.033,1.0:1.033";
  ExpectError([&] { OpenTumDataset(dir, pairs); }, {"listed twice"});
}

TEST(TumDataset, AcceptsCommentsBlankLinesAndCrlf) {
  Sequence s = StandardSequence();
  s.rgb_txt =
      "# c\r\n\r\n   \n1.000000 rgb/1.000000.png\r\n  # indented comment\n"
      "1.033000\trgb/1.033000.png\n";
  const auto ds = OpenTumDataset(s.Write());
  ASSERT_EQ(ds->NumPairs(), 1u);
  EXPECT_EQ(ds->ReadPair(0).v1.image.at(0, 0, 0), 101);
}

TEST(TumDataset, MalformedLinesNameFileLineAndExpectation) {
  {
    Sequence s = StandardSequence();
    s.rgb_txt += "1.2\n";  // line 7: no filename
    ExpectError([&] { OpenTumDataset(s.Write()); },
                {"rgb.txt:7", "expected 'timestamp filename'", "'1.2'"});
  }
  {
    Sequence s = StandardSequence();
    s.depth_txt += "abc depth/x.png\n";  // line 6
    ExpectError([&] { OpenTumDataset(s.Write()); },
                {"depth.txt:6", "expected 'timestamp filename'"});
  }
  {
    Sequence s = StandardSequence();
    s.AddPose("2.5 1 2 3 0 0 1");  // line 5: 7 numbers
    ExpectError([&] { OpenTumDataset(s.Write()); },
                {"groundtruth.txt:5", "tx ty tz qx qy qz qw", "8 numbers"});
  }
  {
    Sequence s = StandardSequence();
    s.AddPose("2.5 1 2 3 0 0 nan 1");
    ExpectError([&] { OpenTumDataset(s.Write()); }, {"groundtruth.txt:5"});
  }
  {
    Sequence s = StandardSequence();
    s.AddPose("2.5 1 2 3 0 0 0 2");  // not a unit quaternion
    ExpectError([&] { OpenTumDataset(s.Write()); },
                {"groundtruth.txt:5", "unit quaternion"});
  }
  {
    Sequence s = StandardSequence();
    s.AddRgb("1.05", 1);  // line 7, after 1.100000
    ExpectError([&] { OpenTumDataset(s.Write()); },
                {"rgb.txt:7", "increase", "1.05 after 1.100000"});
  }
}

TEST(TumDataset, MissingFilesAreNamed) {
  {
    Sequence s = StandardSequence();
    const std::string dir = s.Write();
    fs::remove(fs::path(dir) / "groundtruth.txt");
    ExpectError([&] { OpenTumDataset(dir); }, {"groundtruth.txt", "missing"});
  }
  ExpectError([&] { OpenTumDataset("/nonexistent/fr1_seq"); },
              {"/nonexistent/fr1_seq", "not a directory"});
  {
    Sequence s = StandardSequence();
    const std::string dir = s.Write();
    fs::remove(fs::path(dir) / "rgb" / "1.033000.png");
    const auto ds = OpenTumDataset(dir);
    ExpectError([&] { ds->ReadPair(1); }, {"rgb/1.033000.png", "missing"});
  }
  {
    Sequence s = StandardSequence();
    const std::string dir = s.Write();
    WriteDepth(fs::path(dir) / "depth" / "0.990000.png", 5000, kWidth + 1,
               kHeight);
    const auto ds = OpenTumDataset(dir);
    ExpectError([&] { ds->ReadPair(0); }, {"depth/0.990000.png", "9x6", "8x6"});
  }
  {
    Sequence s = StandardSequence();
    s.rgb_txt = "# nothing\n";
    ExpectError([&] { OpenTumDataset(s.Write()); }, {"rgb.txt", "no images"});
  }
}

TEST(TumCamera, DefaultsFromPathAndFlagInPixelIndexCoordinates) {
  const PinholeCamera fr1 = TumCamera("/data/rgbd_dataset_freiburg1_xyz", "");
  EXPECT_EQ(fr1.fx, 525.0);
  EXPECT_EQ(fr1.fy, 525.0);
  EXPECT_EQ(fr1.cx, 320.0);  // 319.5 + 0.5
  EXPECT_EQ(fr1.cy, 240.0);
  EXPECT_EQ(fr1.skew, 0.0);
  EXPECT_EQ(TumCamera("/data/tum_fr2_desk/", "").fx, 525.0);
  const PinholeCamera fr3 =
      TumCamera("/data/tum/rgbd_dataset_freiburg3_long", "");
  EXPECT_EQ(fr3.fx, 535.4);
  EXPECT_EQ(fr3.fy, 539.2);
  EXPECT_DOUBLE_EQ(fr3.cx, 320.6);
  EXPECT_DOUBLE_EQ(fr3.cy, 248.1);
  // The innermost component naming a camera wins.
  EXPECT_EQ(TumCamera("/fr1/FR3_copy", "").fx, 535.4);

  const PinholeCamera flag = TumCamera("/anything", "517.3, 516.5,318.6,255.3");
  EXPECT_EQ(flag.fx, 517.3);
  EXPECT_EQ(flag.fy, 516.5);
  EXPECT_DOUBLE_EQ(flag.cx, 319.1);
  EXPECT_DOUBLE_EQ(flag.cy, 255.8);

  ExpectError([] { TumCamera("/data/fr10_seq", ""); }, {"fr1, fr2 or fr3"});
  ExpectError([] { TumCamera("/data/seq", ""); }, {"/data/seq", "fx,fy,cx,cy"});
  ExpectError([] { TumCamera("/fr1", "1,2,3"); }, {"'1,2,3'"});
  ExpectError([] { TumCamera("/fr1", "1,2,3,x"); }, {"fx,fy,cx,cy"});
  ExpectError([] { TumCamera("/fr1", "0,2,3,4"); }, {"fx, fy > 0"});
}

TEST(TumDataset, IntrinsicsFlagReachesFrames) {
  DatasetOptions o;
  o.tum_intrinsics = "500,501,3.5,2.5";
  const ImagePair p =
      OpenTumDataset(StandardSequence().Write(), o)->ReadPair(0);
  EXPECT_EQ(p.v0.camera.fx, 500.0);
  EXPECT_EQ(p.v1.camera.fy, 501.0);
  EXPECT_EQ(p.v1.camera.cx, 4.0);
  EXPECT_EQ(p.v1.camera.cy, 3.0);
}

// Rotation matrix of the unit quaternion (x, y, z, w), written out by hand.
Eigen::Matrix3d RotationOfQuaternion(double x, double y, double z, double w) {
  const double n = std::sqrt(x * x + y * y + z * z + w * w);
  x /= n, y /= n, z /= n, w /= n;
  Eigen::Matrix3d r;
  r << 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),  //
      2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),   //
      2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y);
  return r;
}

TEST(TumDatasetReal, Fr1XyzLoadsWithGroundTruthPoses) {
  REGNET_REQUIRE_SHARED(dir, "data/tum_fr1_xyz");
  const auto ds = OpenTumDataset(dir);
  ASSERT_EQ(ds->NumPairs(), 2u);
  EXPECT_EQ(ds->PairNames()[0], "1305031102.175304_1305031102.211214");
  EXPECT_EQ(ds->PairNames()[1], "1305031102.211214_1305031102.275326");
  const ImagePair p0 = ds->ReadPair(0);
  const ImagePair p1 = ds->ReadPair(1);

  // groundtruth.txt line 3: 1305031102.175304 1.3434 0.6271 1.6606 0.6583
  // 0.6112 -0.2938 -0.3266 is world_from_cam of the first frame.
  const Rigid3d w0 = p0.v0.cam_from_world.Inverse();
  EXPECT_NEAR((w0.translation - Eigen::Vector3d(1.3434, 0.6271, 1.6606)).norm(),
              0, 1e-12);
  EXPECT_NEAR(
      (w0.rotation - RotationOfQuaternion(0.6583, 0.6112, -0.2938, -0.3266))
          .norm(),
      0, 1e-12);
  const Rigid3d w2 = p1.v1.cam_from_world.Inverse();
  EXPECT_NEAR((w2.translation - Eigen::Vector3d(1.3160, 0.6254, 1.6302)).norm(),
              0, 1e-12);
  EXPECT_NEAR(
      (w2.rotation - RotationOfQuaternion(0.6609, 0.6199, -0.2893, -0.3086))
          .norm(),
      0, 1e-12);
  // Both pairs share the middle frame.
  EXPECT_TRUE(p0.v1.cam_from_world.ToMatrix() ==
              p1.v0.cam_from_world.ToMatrix());

  // Relative motion: the camera centres are |c1 - c0| apart.
  const Eigen::Vector3d c0(1.3434, 0.6271, 1.6606), c1(1.3303, 0.6256, 1.6464);
  EXPECT_NEAR(p0.cam1_from_cam0().translation.norm(), (c1 - c0).norm(), 1e-9);

  EXPECT_EQ(p0.v0.image.width(), 640);
  EXPECT_EQ(p0.v0.image.height(), 480);
  EXPECT_EQ(p0.v0.camera.fx, 525.0);
  EXPECT_EQ(p0.v0.camera.cx, 320.0);

  // Frame 0 takes depth/1305031102.160407.png (15 ms earlier), frame 2 the one
  // 12 ms earlier; both decoded as value / 5000.
  const cv::Mat raw0 =
      cv::imread(dir + "/depth/1305031102.160407.png", cv::IMREAD_UNCHANGED);
  const cv::Mat raw2 =
      cv::imread(dir + "/depth/1305031102.262886.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw0.type(), CV_16UC1);
  size_t valid = 0;
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      ASSERT_EQ(p0.v0.depth.at(x, y),
                static_cast<float>(raw0.at<uint16_t>(y, x) / 5000.0));
      ASSERT_EQ(p1.v1.depth.at(x, y),
                static_cast<float>(raw2.at<uint16_t>(y, x) / 5000.0));
      valid += p0.v0.depth.at(x, y) > 0;
    }
  }
  // A desk scene from about a metre away: most pixels valid, none beyond 10 m.
  EXPECT_GT(valid, 640u * 480u / 2);
  float max_depth = 0;
  for (float d : p0.v0.depth.vector()) max_depth = std::max(max_depth, d);
  EXPECT_LT(max_depth, 10.0f);
  EXPECT_GT(max_depth, 0.5f);
}

TEST(TumTrajectory, WrittenFileReadsBackAsTheSamePoses) {
  const std::string path = test::MakeTempDir("tum_trajectory") + "/traj.txt";
  std::vector<TumPose> poses;
  for (int k = 0; k < 4; ++k) {
    TumPose p;
    p.timestamp = "1305031102." + std::to_string(175304 + 33000 * k);
    p.time = std::stod(p.timestamp);
    // Rotations past 180 deg about a tilted axis: a quaternion with w < 0
    // before it is made canonical.
    p.world_from_cam = Rigid3d(
        Eigen::AngleAxisd(1.2 * k, Eigen::Vector3d(0.3, -1, 0.5).normalized())
            .toRotationMatrix(),
        Eigen::Vector3d(1.3 - 0.01 * k, 0.62, 1.66 + 0.02 * k));
    poses.push_back(p);
  }
  WriteTumTrajectory(poses, path);
  const std::vector<TumPose> back = ReadTumTrajectory(path);
  ASSERT_EQ(back.size(), poses.size());
  for (size_t k = 0; k < poses.size(); ++k) {
    EXPECT_EQ(back[k].timestamp, poses[k].timestamp);
    EXPECT_DOUBLE_EQ(back[k].time, poses[k].time);
    EXPECT_TRUE(back[k].world_from_cam.ToMatrix().isApprox(
        poses[k].world_from_cam.ToMatrix(), 1e-8))
        << "pose " << k;
  }
  // The benchmark's layout: a comment, then 8 columns with qw >= 0.
  std::ifstream file(path);
  std::string line;
  std::getline(file, line);
  EXPECT_EQ(line.rfind("# timestamp tx ty tz qx qy qz qw", 0), 0u);
  while (std::getline(file, line)) {
    std::istringstream ss(line);
    std::vector<double> v;
    std::string token;
    while (ss >> token) v.push_back(std::stod(token));
    ASSERT_EQ(v.size(), 8u) << line;
    EXPECT_GE(v[7], 0.0) << line;
  }
  TumPose bad = poses[0];
  bad.timestamp = "1 2";
  ExpectError([&] { WriteTumTrajectory({bad}, path); }, {"timestamp"});
}

TEST(TumTrajectory, ReadsGroundTruthFilesAsTheDatasetDoes) {
  Sequence s = StandardSequence();
  const std::string dir = s.Write();
  const std::vector<TumPose> poses =
      ReadTumTrajectory(dir + "/groundtruth.txt");
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[1].timestamp, "2.0");
  EXPECT_EQ(poses[1].time, 2.0);
  EXPECT_TRUE(
      poses[1].world_from_cam.translation.isApprox(Eigen::Vector3d(1.5, 0, 0)));
  ExpectError([&] { ReadTumTrajectory(dir + "/rgb.txt"); },
              {"rgb.txt:3", "8 numbers"});
}

}  // namespace
}  // namespace regnet
