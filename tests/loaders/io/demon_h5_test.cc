// DeMoN HDF5 reader and writer on synthetic files built in code: round trips
// through the writer, and files written directly with HDF5's C API in every
// string kind and with the optional features of DeMoN's format (several
// viewpoint pairs, sub_views, reserved "." groups, ray_length depth).
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "core/util/check.h"
#include "core/util/parallel.h"
#include "loaders/io/dataset.h"
#include "loaders/io/demon_codec.h"
#include "loaders/io/demon_h5_dataset.h"
#include "loaders/io/demon_h5_writer.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

namespace fs = std::filesystem;

Frame MakeFrame(int w, int h, int seed) {
  std::mt19937 rng(seed);
  Frame f;
  f.image = ImageRgb8(w, h, 3);
  f.depth = ImageF(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        f.image.at(x, y, c) = static_cast<uint8_t>(
            (x * (c + 1) + y * 3 + seed * 17 + (rng() & 3)) & 255);
      }
      f.depth.at(x, y) = 1.0f + 0.05f * x + 0.02f * y + 0.1f * seed;
    }
  }
  f.depth.at(0, 0) = 0.f;
  f.camera.fx = 50.0 + seed;
  f.camera.fy = 52.5 + seed;
  f.camera.cx = w / 2.0 + 0.25;
  f.camera.cy = h / 2.0 - 0.125;
  f.camera.skew = 0.001 * seed;
  const Eigen::Vector3d axis =
      Eigen::Vector3d(0.3, -1.0, 0.2 * seed).normalized();
  f.cam_from_world.rotation =
      Eigen::AngleAxisd(0.1 + 0.05 * seed, axis).toRotationMatrix();
  f.cam_from_world.translation = Eigen::Vector3d(0.1 * seed, -0.2, 1.0 / 3.0);
  return f;
}

ImagePair MakePair(const std::string& name, int w, int h, int seed) {
  ImagePair p;
  p.name = name;
  p.v0 = MakeFrame(w, h, seed);
  p.v1 = MakeFrame(w, h, seed + 1);
  return p;
}

void ExpectHalfDepth(const ImageF& got, const ImageF& want) {
  ASSERT_EQ(got.width(), want.width());
  ASSERT_EQ(got.height(), want.height());
  for (size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got.data()[i], HalfToFloat(FloatToHalf(want.data()[i]))) << i;
  }
}

void ExpectSameCamera(const Frame& got, const Frame& want) {
  EXPECT_TRUE(got.camera == want.camera);
  EXPECT_EQ(got.cam_from_world.rotation, want.cam_from_world.rotation);
  EXPECT_EQ(got.cam_from_world.translation, want.cam_from_world.translation);
}

TEST(DemonH5Writer, LosslessRoundTrip) {
  const std::string path = test::MakeTempDir() + "/pairs.h5";
  std::vector<ImagePair> pairs = {MakePair("b_pair", 20, 12, 1),
                                  MakePair("a_pair", 20, 12, 3),
                                  MakePair("c_pair", 8, 6, 5)};
  pairs[2].v1.depth = ImageF();  // a view without depth
  {
    WriteOptions options;
    options.lossless = true;
    auto writer = CreatePairWriter(path, options);
    for (const auto& p : pairs) writer->Write(p);
    EXPECT_FALSE(fs::exists(path));  // nothing under the final name yet
    writer->Commit();
  }
  ASSERT_TRUE(fs::exists(path));
  // No temporary left beside it.
  int files = 0;
  for (const auto& e : fs::directory_iterator(fs::path(path).parent_path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);

  auto dataset = OpenDataset(path);
  ASSERT_EQ(dataset->PairNames(),
            (std::vector<std::string>{"a_pair", "b_pair", "c_pair"}));
  for (const auto& want : pairs) {
    const ImagePair got = dataset->ReadPair(dataset->IndexOf(want.name));
    EXPECT_EQ(got.name, want.name);
    EXPECT_EQ(got.v0.image, want.v0.image);
    EXPECT_EQ(got.v1.image, want.v1.image);
    ExpectHalfDepth(got.v0.depth, want.v0.depth);
    if (want.v1.depth.empty()) {
      EXPECT_EQ(got.v1.depth, ImageF(8, 6, 1, 0.f));
    } else {
      ExpectHalfDepth(got.v1.depth, want.v1.depth);
    }
    ExpectSameCamera(got.v0, want.v0);
    ExpectSameCamera(got.v1, want.v1);
    // Without the pixels: everything else as ReadPair gives it.
    const ImagePair geometry =
        dataset->ReadPairGeometry(dataset->IndexOf(want.name));
    EXPECT_TRUE(geometry.v0.image.empty());
    EXPECT_TRUE(geometry.v1.image.empty());
    EXPECT_EQ(geometry.v0.depth, got.v0.depth);
    EXPECT_EQ(geometry.v1.depth, got.v1.depth);
    ExpectSameCamera(geometry.v0, want.v0);
    ExpectSameCamera(geometry.v1, want.v1);
  }
}

TEST(DemonH5Writer, UncommittedLeavesNothing) {
  const std::string dir = test::MakeTempDir();
  {
    auto writer = CreatePairWriter(dir + "/x.h5");
    writer->Write(MakePair("p", 16, 16, 1));
    EXPECT_THROW(writer->Write(MakePair("p", 16, 16, 1)), Error);  // duplicate
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(DemonH5Writer, ReservedAndNestedNamesAreMapped) {
  EXPECT_EQ(DemonGroupName("group/1"), "group_1");
  EXPECT_EQ(DemonGroupName(".config"), "_.config");
  EXPECT_THROW(DemonGroupName(""), Error);
}

TEST(DemonH5Writer, LossyQualityIsClose) {
  const std::string path = test::MakeTempDir() + "/lossy.h5";
  const ImagePair pair = MakePair("p", 64, 48, 2);
  auto writer = CreatePairWriter(path);  // quality 90 by default
  writer->Write(pair);
  writer->Commit();
  const ImagePair got = OpenDataset(path)->ReadPair(0);
  double err = 0;
  for (size_t i = 0; i < got.v0.image.size(); ++i) {
    err += std::abs(int(got.v0.image.data()[i]) - int(pair.v0.image.data()[i]));
  }
  EXPECT_LT(err / got.v0.image.size(), 8.0);
}

// --- Files written directly through the C API -------------------------------

enum class StringKind { kNullTerm, kNullPad, kSpacePad, kVariable };

void PutString(hid_t obj, const char* name, const std::string& value,
               StringKind kind) {
  hid_t type = H5Tcopy(H5T_C_S1);
  hid_t space = H5Screate(H5S_SCALAR);
  if (kind == StringKind::kVariable) {
    H5Tset_size(type, H5T_VARIABLE);
    hid_t attr = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    const char* data = value.c_str();
    H5Awrite(attr, type, &data);
    H5Aclose(attr);
  } else {
    // Pad the storage beyond the value to exercise the padding kinds.
    const size_t size = value.size() + 3;
    H5Tset_size(type, size);
    std::string buffer = value;
    if (kind == StringKind::kNullTerm) {
      H5Tset_strpad(type, H5T_STR_NULLTERM);
      buffer.resize(size, '\0');
    } else if (kind == StringKind::kNullPad) {
      H5Tset_strpad(type, H5T_STR_NULLPAD);
      buffer.resize(size, '\0');
    } else {
      H5Tset_strpad(type, H5T_STR_SPACEPAD);
      buffer.resize(size, ' ');
    }
    hid_t attr = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(attr, type, buffer.data());
    H5Aclose(attr);
  }
  H5Sclose(space);
  H5Tclose(type);
}

void PutInts(hid_t obj, const char* name, const std::vector<int>& values) {
  const hsize_t n = values.size();
  hid_t space = H5Screate_simple(1, &n, nullptr);
  hid_t attr =
      H5Acreate2(obj, name, H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(attr, H5T_NATIVE_INT, values.data());
  H5Aclose(attr);
  H5Sclose(space);
}

hid_t PutBytes(hid_t loc, const char* name, const std::vector<uint8_t>& bytes,
               hid_t file_type = H5T_STD_I8LE) {
  const hsize_t n = bytes.size();
  hid_t space = H5Screate_simple(1, &n, nullptr);
  hid_t ds = H5Dcreate2(loc, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT,
                        H5P_DEFAULT);
  // Signed memory type: no value conversion into the int8 file type.
  H5Dwrite(ds, H5T_NATIVE_SCHAR, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
  H5Sclose(space);
  return ds;
}

// What to write for one view.
struct ViewSpec {
  Frame frame;
  StringKind kind = StringKind::kNullPad;
  std::string depth_metric = "camera_z";
  int sub_views = 0;  // > 1: image and depth as groups "0".."n-1"
  // Damage for error tests.
  bool image_as_float = false;
  bool omit_camera = false;
  int extents_width_delta = 0;
  bool corrupt_webp = false;
  bool corrupt_lz4 = false;
  std::string image_format = "webp";
};

void PutImageAndDepth(hid_t image_loc, const char* image_name, hid_t depth_loc,
                      const char* depth_name, const ViewSpec& spec,
                      const Frame& frame) {
  std::vector<uint8_t> image = EncodeWebp(frame.image, 90, true);
  if (spec.corrupt_webp) {
    for (size_t i = 30; i < image.size(); ++i) image[i] ^= 0x5a;
  }
  hid_t ds;
  if (spec.image_as_float) {
    const hsize_t n = 4;
    hid_t space = H5Screate_simple(1, &n, nullptr);
    ds = H5Dcreate2(image_loc, image_name, H5T_IEEE_F32LE, space, H5P_DEFAULT,
                    H5P_DEFAULT, H5P_DEFAULT);
    const float v[4] = {1, 2, 3, 4};
    H5Dwrite(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Sclose(space);
  } else {
    ds = PutBytes(image_loc, image_name, image);
  }
  PutString(ds, "format", spec.image_format, spec.kind);
  H5Dclose(ds);

  std::vector<uint8_t> depth = EncodeLz4HalfDepth(frame.depth);
  if (spec.corrupt_lz4) depth.resize(depth.size() / 3);
  ds = PutBytes(depth_loc, depth_name, depth);
  PutString(ds, "format", "lz4half", spec.kind);
  PutString(ds, "depth_metric", spec.depth_metric, spec.kind);
  PutInts(
      ds, "extents",
      {frame.depth.height(), frame.depth.width() + spec.extents_width_delta});
  H5Dclose(ds);
}

void PutView(hid_t t0, int index, const ViewSpec& spec) {
  const std::string name = "v" + std::to_string(index);
  hid_t view =
      H5Gcreate2(t0, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (spec.sub_views > 1) {
    PutInts(view, "sub_views", {spec.sub_views});
    hid_t images =
        H5Gcreate2(view, "image", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    hid_t depths =
        H5Gcreate2(view, "depth", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    for (int s = 0; s < spec.sub_views; ++s) {
      // Sub-view s differs from sub-view 0 so the test can tell them apart.
      Frame sub = spec.frame;
      for (size_t i = 0; i < sub.image.size(); ++i)
        sub.image.data()[i] += 40 * s;
      const std::string n = std::to_string(s);
      PutImageAndDepth(images, n.c_str(), depths, n.c_str(), spec, sub);
    }
    H5Gclose(images);
    H5Gclose(depths);
  } else {
    PutImageAndDepth(view, "image", view, "depth", spec, spec.frame);
  }
  if (!spec.omit_camera) {
    double c[17];
    const Frame& f = spec.frame;
    c[0] = f.camera.fx;
    c[1] = f.camera.fy;
    c[2] = f.camera.skew;
    c[3] = f.camera.cx;
    c[4] = f.camera.cy;
    for (int col = 0; col < 3; ++col)
      for (int row = 0; row < 3; ++row)
        c[5 + 3 * col + row] = f.cam_from_world.rotation(row, col);
    for (int i = 0; i < 3; ++i) c[14 + i] = f.cam_from_world.translation(i);
    const hsize_t n = 17;
    hid_t space = H5Screate_simple(1, &n, nullptr);
    hid_t ds = H5Dcreate2(view, "camera", H5T_IEEE_F64LE, space, H5P_DEFAULT,
                          H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, c);
    PutString(
        ds, "format", "pinhole",
        spec.kind == StringKind::kNullPad ? StringKind::kVariable : spec.kind);
    H5Dclose(ds);
    H5Sclose(space);
  }
  H5Gclose(view);
}

// Writes one scene group with the given views and viewpoint_pairs (empty: no
// attribute).
void PutScene(hid_t file, const std::string& group,
              const std::vector<ViewSpec>& views,
              const std::vector<int>& viewpoint_pairs) {
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  const std::string path = "/" + group + "/frames/t0";
  hid_t t0 = H5Gcreate2(file, path.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT);
  H5Pclose(lcpl);
  if (!viewpoint_pairs.empty()) PutInts(t0, "viewpoint_pairs", viewpoint_pairs);
  for (size_t i = 0; i < views.size(); ++i)
    PutView(t0, static_cast<int>(i), views[i]);
  H5Gclose(t0);
}

std::vector<ViewSpec> TwoViews(int seed,
                               StringKind kind = StringKind::kNullPad) {
  std::vector<ViewSpec> views(2);
  views[0].frame = MakeFrame(12, 10, seed);
  views[1].frame = MakeFrame(12, 10, seed + 1);
  views[0].kind = views[1].kind = kind;
  return views;
}

class DemonH5File : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = test::MakeTempDir() + "/t.h5";
    file_ = H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(file_, 0);
  }
  void Close() {
    if (file_ >= 0) H5Fclose(file_);
    file_ = -1;
  }
  void TearDown() override { Close(); }
  std::unique_ptr<PairDataset> Open() {
    Close();
    return OpenDemonH5Dataset(path_);
  }
  // The error of ReadPair(index) (of ReadPairGeometry with `geometry`).
  std::string ErrorOf(size_t index, bool geometry = false) {
    try {
      auto dataset = Open();
      if (geometry) {
        dataset->ReadPairGeometry(index);
      } else {
        dataset->ReadPair(index);
      }
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }

  std::string path_;
  hid_t file_ = -1;
};

TEST_F(DemonH5File, EveryStringKindReads) {
  const StringKind kinds[] = {StringKind::kNullTerm, StringKind::kNullPad,
                              StringKind::kSpacePad, StringKind::kVariable};
  for (int k = 0; k < 4; ++k) {
    PutScene(file_, "scene" + std::to_string(k), TwoViews(k, kinds[k]), {0, 1});
  }
  auto ds = Open();
  ASSERT_EQ(ds->NumPairs(), 4u);
  for (int k = 0; k < 4; ++k) {
    const ImagePair p = ds->ReadPair(k);
    EXPECT_EQ(p.name, "scene" + std::to_string(k));
    EXPECT_EQ(p.v0.image, MakeFrame(12, 10, k).image);
    ExpectHalfDepth(p.v1.depth, MakeFrame(12, 10, k + 1).depth);
    ExpectSameCamera(p.v1, MakeFrame(12, 10, k + 1));
  }
}

TEST_F(DemonH5File, SeveralViewpointPairsAndReservedGroups) {
  std::vector<ViewSpec> views = TwoViews(1);
  views.push_back(ViewSpec());
  views[2].frame = MakeFrame(12, 10, 9);
  PutScene(file_, "multi", views, {0, 1, 0, 2, 2, 1});
  PutScene(file_, "single", TwoViews(4), {});  // no attribute: [0 1]
  PutScene(file_, ".config", TwoViews(5), {0, 1});
  auto ds = Open();
  ASSERT_EQ(ds->PairNames(), (std::vector<std::string>{"multi/0", "multi/1",
                                                       "multi/2", "single"}));
  const ImagePair p2 = ds->ReadPair(2);  // (v2, v1)
  EXPECT_EQ(p2.v0.camera.fx, MakeFrame(12, 10, 9).camera.fx);
  EXPECT_EQ(p2.v1.camera.fx, MakeFrame(12, 10, 2).camera.fx);
  const ImagePair p1 = ds->ReadPair(ds->IndexOf("multi/1"));  // (v0, v2)
  EXPECT_EQ(p1.v0.image, MakeFrame(12, 10, 1).image);
  EXPECT_EQ(p1.v1.image, MakeFrame(12, 10, 9).image);
  EXPECT_EQ(ds->ReadPair(3).v0.image, MakeFrame(12, 10, 4).image);
}

TEST_F(DemonH5File, SubViewZeroIsRead) {
  std::vector<ViewSpec> views = TwoViews(2);
  views[0].sub_views = 3;
  views[1].sub_views = 2;
  PutScene(file_, "s", views, {0, 1});
  const ImagePair p = Open()->ReadPair(0);
  EXPECT_EQ(p.v0.image, MakeFrame(12, 10, 2).image);
  EXPECT_EQ(p.v1.image, MakeFrame(12, 10, 3).image);
  ExpectHalfDepth(p.v0.depth, MakeFrame(12, 10, 2).depth);
}

TEST_F(DemonH5File, RayLengthBecomesCameraZ) {
  std::vector<ViewSpec> views = TwoViews(3);
  Frame& f = views[0].frame;
  const ImageF z = f.depth;
  const Eigen::Matrix3d k_inv = f.camera.KInverse();
  for (int y = 0; y < f.depth.height(); ++y) {
    for (int x = 0; x < f.depth.width(); ++x) {
      f.depth.at(x, y) = static_cast<float>(
          z.at(x, y) * (k_inv * Eigen::Vector3d(x + 0.5, y + 0.5, 1)).norm());
    }
  }
  views[0].depth_metric = "ray_length";
  // NaN / inf / negative stored depth reads as invalid.
  views[1].frame.depth.at(1, 1) = std::nanf("");
  views[1].frame.depth.at(2, 1) = std::numeric_limits<float>::infinity();
  PutScene(file_, "r", views, {0, 1});
  const ImagePair p = Open()->ReadPair(0);
  for (int y = 0; y < z.height(); ++y) {
    for (int x = 0; x < z.width(); ++x) {
      EXPECT_NEAR(p.v0.depth.at(x, y), z.at(x, y), 2e-3 * z.at(x, y) + 1e-6);
    }
  }
  EXPECT_EQ(p.v0.depth.at(0, 0), 0.f);
  EXPECT_EQ(p.v1.depth.at(1, 1), 0.f);
  EXPECT_EQ(p.v1.depth.at(2, 1), 0.f);
  EXPECT_GT(p.v1.depth.at(3, 1), 0.f);
}

TEST_F(DemonH5File, WrongDatatypeIsNamed) {
  std::vector<ViewSpec> views = TwoViews(1);
  views[1].image_as_float = true;
  PutScene(file_, "bad", views, {0, 1});
  const std::string msg = ErrorOf(0);
  EXPECT_NE(msg.find(path_ + ": pair 'bad': v1/image"), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("int8"), std::string::npos) << msg;
}

TEST_F(DemonH5File, MissingDatasetIsNamed) {
  std::vector<ViewSpec> views = TwoViews(1);
  views[0].omit_camera = true;
  PutScene(file_, "bad", views, {0, 1});
  const std::string msg = ErrorOf(0);
  EXPECT_NE(msg.find("pair 'bad': v0: missing dataset 'camera'"),
            std::string::npos)
      << msg;
}

TEST_F(DemonH5File, ExtentsMismatchIsNamed) {
  std::vector<ViewSpec> views = TwoViews(1);
  views[0].extents_width_delta = 1;
  PutScene(file_, "bad", views, {0, 1});
  for (bool geometry : {false, true}) {
    const std::string msg = ErrorOf(0, geometry);
    EXPECT_NE(
        msg.find("pair 'bad': v0/depth: LZ4 block decompresses to 240 bytes, "
                 "expected h*w*2 = 260"),
        std::string::npos)
        << msg;
  }
}

TEST_F(DemonH5File, CorruptPayloadsAreNamed) {
  std::vector<ViewSpec> views = TwoViews(1);
  views[0].corrupt_lz4 = true;
  views[1].corrupt_webp = true;
  PutScene(file_, "a", views, {0, 1});
  std::vector<ViewSpec> views2 = TwoViews(1);
  views2[1].corrupt_webp = true;
  PutScene(file_, "b", views2, {0, 1});
  std::vector<ViewSpec> views3 = TwoViews(1);
  views3[0].image_format = "png";
  PutScene(file_, "c", views3, {0, 1});
  EXPECT_NE(ErrorOf(0).find("pair 'a': v0/depth: corrupt LZ4"),
            std::string::npos)
      << ErrorOf(0);
  EXPECT_NE(ErrorOf(1).find("pair 'b': v1/image: "), std::string::npos)
      << ErrorOf(1);
  EXPECT_NE(ErrorOf(1).find("WebP"), std::string::npos) << ErrorOf(1);
  EXPECT_NE(ErrorOf(2).find("format is 'png', expected 'webp'"),
            std::string::npos)
      << ErrorOf(2);
  Close();
  file_ = H5Fopen(path_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  PutScene(file_, "d", TwoViews(1), {0, 1, 2});  // odd viewpoint_pairs
  Close();
  try {
    OpenDemonH5Dataset(path_);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "group 'd'/frames/t0: viewpoint_pairs has 3"),
              std::string::npos)
        << e.what();
  }
}

TEST(DemonH5Dataset, BadFilesGiveCleanErrors) {
  const std::string dir = test::MakeTempDir();
  EXPECT_THROW(OpenDataset(dir + "/missing.h5"), Error);
  try {
    OpenDataset(dir + "/missing.h5");
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos);
  }
  {
    std::FILE* f = std::fopen((dir + "/text.h5").c_str(), "w");
    std::fputs("not hdf5 at all", f);
    std::fclose(f);
  }
  EXPECT_THROW(OpenDataset(dir + "/text.h5"), Error);
  // A truncated real file.
  const std::string path = dir + "/ok.h5";
  {
    auto w = CreatePairWriter(path);
    w->Write(MakePair("p", 32, 24, 1));
    w->Commit();
  }
  const auto size = fs::file_size(path);
  fs::resize_file(path, size / 2);
  EXPECT_THROW(OpenDataset(path)->ReadPair(0), Error);
}

TEST(DemonH5Dataset, ConcurrentReadsMatchSequential) {
  const std::string path = test::MakeTempDir() + "/c.h5";
  {
    WriteOptions options;
    options.lossless = true;
    auto w = CreatePairWriter(path, options);
    ParallelFor(8, 4, [&](int i) {
      w->Write(MakePair("p" + std::to_string(i), 24, 16, i));
    });
    w->Commit();
  }
  auto ds = OpenDataset(path);
  ASSERT_EQ(ds->NumPairs(), 8u);
  std::vector<ImagePair> parallel(8);
  ParallelFor(8, 4, [&](int i) { parallel[i] = ds->ReadPair(i); });
  for (int i = 0; i < 8; ++i) {
    const ImagePair seq = ds->ReadPair(i);
    EXPECT_EQ(parallel[i].v0.image, seq.v0.image);
    EXPECT_EQ(parallel[i].v1.depth, seq.v1.depth);
    EXPECT_EQ(seq.v0.image, MakePair("", 24, 16, i).v0.image);
  }
}

// The writer's datatypes are those of DeMoN's real files.
TEST(DemonH5Writer, DatatypesMatchDemonFiles) {
  const std::string path = test::MakeTempDir() + "/types.h5";
  {
    auto w = CreatePairWriter(path);
    w->Write(MakePair("p", 16, 8, 1));
    w->Commit();
  }
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  auto string_kind = [&](const char* obj, const char* attr, size_t* size) {
    hid_t a = H5Aopen_by_name(file, obj, attr, H5P_DEFAULT, H5P_DEFAULT);
    hid_t t = H5Aget_type(a);
    EXPECT_EQ(H5Tget_class(t), H5T_STRING);
    const bool variable = H5Tis_variable_str(t) > 0;
    *size = variable ? 0 : H5Tget_size(t);
    const H5T_str_t pad = H5Tget_strpad(t);
    H5Tclose(t);
    H5Aclose(a);
    return std::make_pair(variable, pad);
  };
  size_t size = 0;
  auto k = string_kind("/p/frames/t0/v0/image", "format", &size);
  EXPECT_FALSE(k.first);
  EXPECT_EQ(k.second, H5T_STR_NULLPAD);
  EXPECT_EQ(size, 4u);
  k = string_kind("/p/frames/t0/v1/depth", "format", &size);
  EXPECT_EQ(k.second, H5T_STR_NULLPAD);
  EXPECT_EQ(size, 7u);
  k = string_kind("/p/frames/t0/v1/depth", "depth_metric", &size);
  EXPECT_EQ(size, 8u);
  // Fixed length on purpose (the real files: variable length), see the header.
  k = string_kind("/p/frames/t0/v0/camera", "format", &size);
  EXPECT_FALSE(k.first);
  EXPECT_EQ(size, 7u);

  auto dataset_type = [&](const char* name) {
    hid_t d = H5Dopen2(file, name, H5P_DEFAULT);
    hid_t t = H5Dget_type(d);
    const bool eq_i8 = H5Tequal(t, H5T_STD_I8LE) > 0;
    const bool eq_f64 = H5Tequal(t, H5T_IEEE_F64LE) > 0;
    H5Tclose(t);
    H5Dclose(d);
    return eq_i8 ? 8 : eq_f64 ? 64 : 0;
  };
  EXPECT_EQ(dataset_type("/p/frames/t0/v0/image"), 8);
  EXPECT_EQ(dataset_type("/p/frames/t0/v0/depth"), 8);
  EXPECT_EQ(dataset_type("/p/frames/t0/v0/camera"), 64);

  auto int_attr = [&](const char* obj, const char* attr) {
    hid_t a = H5Aopen_by_name(file, obj, attr, H5P_DEFAULT, H5P_DEFAULT);
    hid_t t = H5Aget_type(a);
    EXPECT_GT(H5Tequal(t, H5T_STD_I32LE), 0);
    int v[2] = {-1, -1};
    H5Aread(a, H5T_NATIVE_INT, v);
    H5Tclose(t);
    H5Aclose(a);
    return std::vector<int>{v[0], v[1]};
  };
  EXPECT_EQ(int_attr("/p/frames/t0", "viewpoint_pairs"),
            (std::vector<int>{0, 1}));
  EXPECT_EQ(int_attr("/p/frames/t0/v0/depth", "extents"),
            (std::vector<int>{8, 16}));
  H5Fclose(file);
}

}  // namespace
}  // namespace regnet
