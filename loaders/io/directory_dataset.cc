#include "loaders/io/directory_dataset.h"

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <utility>
#include <vector>

#include "core/util/check.h"
#include "core/util/file_util.h"
#include "loaders/io/exr_depth.h"

namespace regnet {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kCamerasFile = "cameras.json";
// Tolerance for "R is a rotation": loose, because DeMoN's own files store
// rotations rounded to float precision and worse (rgbd_dev.h5: |R R^T - I| up
// to 3.4e-4), and those must convert; it still rejects scaled or garbage
// matrices.
constexpr double kRotationTolerance = 1e-2;
// cam1_from_cam0 is printed exactly, so only a hand edit can disagree.
constexpr double kConsistencyTolerance = 1e-6;

// ---------------------------------------------------------------- images,
// depth

void WriteRgbPng(const std::string& path, const ImageRgb8& image) {
  REGNET_CHECK(image.channels() == 3 && !image.empty())
      << path << ": expected a non-empty 3-channel RGB8 image, got "
      << image.width() << "x" << image.height() << "x" << image.channels();
  const cv::Mat rgb(image.height(), image.width(), CV_8UC3,
                    const_cast<uint8_t*>(image.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  bool ok = false;
  try {
    ok = cv::imwrite(path, bgr);
  } catch (const cv::Exception& e) {
    REGNET_THROW() << path << ": cannot write PNG: " << e.what();
  }
  REGNET_CHECK(ok) << path << ": cannot write PNG";
}

ImageRgb8 ReadRgbPng(const std::string& path) {
  REGNET_CHECK(IsFile(path)) << path << ": missing (expected an RGB8 PNG)";
  cv::Mat raw;
  try {
    raw = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    REGNET_THROW() << path << ": cannot read image: " << e.what();
  }
  REGNET_CHECK(!raw.empty())
      << path << ": cannot read image (corrupt or not a PNG)";
  REGNET_CHECK(raw.depth() == CV_8U)
      << path << ": expected 8 bits per channel (RGB8), got OpenCV depth "
      << raw.depth();
  ImageRgb8 image(raw.cols, raw.rows, 3);
  cv::Mat rgb(raw.rows, raw.cols, CV_8UC3, image.data());
  switch (raw.channels()) {
    case 1:
      cv::cvtColor(raw, rgb, cv::COLOR_GRAY2RGB);
      break;
    case 3:
      cv::cvtColor(raw, rgb, cv::COLOR_BGR2RGB);
      break;
    case 4:
      cv::cvtColor(raw, rgb, cv::COLOR_BGRA2RGB);
      break;
    default:
      REGNET_THROW() << path << ": expected 1, 3 or 4 channels, got "
                     << raw.channels();
  }
  REGNET_CHECK(rgb.data == image.data())
      << path << ": internal: conversion copied";
  return image;
}

// Depth to write: the view's depth, or all-invalid when the view has none; NaN
// and inf become 0 (invalid).
ImageF DepthToWrite(const Frame& frame, const std::string& what) {
  if (frame.depth.empty()) {
    return ImageF(frame.image.width(), frame.image.height(), 1, 0.0f);
  }
  REGNET_CHECK(frame.depth.channels() == 1 &&
               frame.depth.width() == frame.image.width() &&
               frame.depth.height() == frame.image.height())
      << what << ": depth is " << frame.depth.width() << "x"
      << frame.depth.height() << "x" << frame.depth.channels()
      << ", expected one channel of the image size " << frame.image.width()
      << "x" << frame.image.height();
  ImageF depth = frame.depth;
  for (float& d : depth.vector()) {
    if (!std::isfinite(d)) d = 0.0f;
  }
  return depth;
}

void WriteDepthExr(const std::string& path, const ImageF& depth) {
  GetExrDepthCodec().Write(path, depth);
}

void WriteDepthPngMillimetres(const std::string& path, const ImageF& depth) {
  cv::Mat mm(depth.height(), depth.width(), CV_16UC1);
  for (int y = 0; y < depth.height(); ++y) {
    uint16_t* row = mm.ptr<uint16_t>(y);
    for (int x = 0; x < depth.width(); ++x) {
      const double v = std::round(static_cast<double>(depth.at(x, y)) * 1000.0);
      // Out of uint16 range cannot be stored: mark invalid rather than clamp.
      row[x] = (v > 0.0 && v <= 65535.0) ? static_cast<uint16_t>(v) : 0;
    }
  }
  bool ok = false;
  try {
    ok = cv::imwrite(path, mm);
  } catch (const cv::Exception& e) {
    REGNET_THROW() << path << ": cannot write PNG: " << e.what();
  }
  REGNET_CHECK(ok) << path << ": cannot write PNG";
}

void CheckDepthSize(const std::string& path, int w, int h, int channels,
                    const ImageRgb8& image) {
  REGNET_CHECK(channels == 1)
      << path << ": expected 1 channel (depth), got " << channels;
  REGNET_CHECK(w == image.width() && h == image.height())
      << path << ": depth is " << w << "x" << h << ", expected the image size "
      << image.width() << "x" << image.height();
}

ImageF ReadDepthExr(const std::string& path, const ImageRgb8& image) {
  int channels = 0;
  ImageF depth = GetExrDepthCodec().Read(path, &channels);
  CheckDepthSize(path, depth.width(), depth.height(), channels, image);
  for (float& d : depth.vector()) {
    if (!std::isfinite(d)) d = 0.0f;
  }
  return depth;
}

ImageF ReadDepthPngMillimetres(const std::string& path,
                               const ImageRgb8& image) {
  cv::Mat raw;
  try {
    raw = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    REGNET_THROW() << path << ": cannot read image: " << e.what();
  }
  REGNET_CHECK(!raw.empty()) << path << ": cannot read depth PNG (corrupt?)";
  REGNET_CHECK(raw.depth() == CV_16U)
      << path << ": expected a uint16 depth PNG in millimetres";
  CheckDepthSize(path, raw.cols, raw.rows, raw.channels(), image);
  ImageF depth(raw.cols, raw.rows, 1);
  for (int y = 0; y < raw.rows; ++y) {
    const uint16_t* row = raw.ptr<uint16_t>(y);
    for (int x = 0; x < raw.cols; ++x) {
      depth.at(x, y) = static_cast<float>(row[x] / 1000.0);
    }
  }
  return depth;
}

// ---------------------------------------------------------------- cameras.json

json MatrixToJson(const Eigen::Matrix3d& m) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return rows;
}

json VectorToJson(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

void CheckFinite(const std::string& what, const Eigen::MatrixXd& m) {
  REGNET_CHECK(m.allFinite()) << what << ": expected finite camera values";
}

json ViewToJson(const Frame& frame, const std::string& what) {
  const Eigen::Matrix3d k = frame.camera.K();
  CheckFinite(what + " K", k);
  CheckFinite(what + " R", frame.cam_from_world.rotation);
  CheckFinite(what + " t", frame.cam_from_world.translation);
  return {{"K", MatrixToJson(k)},
          {"R", MatrixToJson(frame.cam_from_world.rotation)},
          {"t", VectorToJson(frame.cam_from_world.translation)}};
}

double JsonNumber(const json& j, const std::string& path,
                  const std::string& what) {
  REGNET_CHECK(j.is_number())
      << path << ": " << what << ": expected a number, got " << j.dump();
  const double v = j.get<double>();
  REGNET_CHECK(std::isfinite(v))
      << path << ": " << what << ": expected a finite number";
  return v;
}

const json& JsonMember(const json& j, const char* key, const std::string& path,
                       const std::string& what) {
  REGNET_CHECK(j.is_object()) << path << ": " << what << ": expected an object";
  const auto it = j.find(key);
  REGNET_CHECK(it != j.end())
      << path << ": " << what << ": missing \"" << key << "\"";
  return *it;
}

Eigen::Matrix3d JsonToMatrix(const json& j, const std::string& path,
                             const std::string& what) {
  REGNET_CHECK(j.is_array() && j.size() == 3)
      << path << ": " << what << ": expected a 3x3 matrix as 3 rows";
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    REGNET_CHECK(j[r].is_array() && j[r].size() == 3)
        << path << ": " << what
        << ": expected a 3x3 matrix as 3 rows of 3 numbers";
    for (int c = 0; c < 3; ++c) m(r, c) = JsonNumber(j[r][c], path, what);
  }
  return m;
}

Eigen::Vector3d JsonToVector(const json& j, const std::string& path,
                             const std::string& what) {
  REGNET_CHECK(j.is_array() && j.size() == 3)
      << path << ": " << what << ": expected 3 numbers";
  return {JsonNumber(j[0], path, what), JsonNumber(j[1], path, what),
          JsonNumber(j[2], path, what)};
}

Eigen::Matrix3d JsonToRotation(const json& j, const std::string& path,
                               const std::string& what) {
  const Eigen::Matrix3d r = JsonToMatrix(j, path, what);
  const double error =
      (r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  REGNET_CHECK(error < kRotationTolerance && r.determinant() > 0)
      << path << ": " << what
      << ": expected a rotation matrix (orthonormal, det +1)";
  return r;
}

Rigid3d JsonToRigid(const json& j, const std::string& path,
                    const std::string& what) {
  return Rigid3d(
      JsonToRotation(JsonMember(j, "R", path, what), path, what + ".R"),
      JsonToVector(JsonMember(j, "t", path, what), path, what + ".t"));
}

void JsonToView(const json& j, const std::string& path, const std::string& what,
                Frame* frame) {
  const Eigen::Matrix3d k =
      JsonToMatrix(JsonMember(j, "K", path, what), path, what + ".K");
  REGNET_CHECK(k(1, 0) == 0 && k(2, 0) == 0 && k(2, 1) == 0 && k(2, 2) == 1 &&
               k(0, 0) > 0 && k(1, 1) > 0)
      << path << ": " << what
      << ".K: expected [[fx, skew, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > "
         "0";
  frame->camera.fx = k(0, 0);
  frame->camera.skew = k(0, 1);
  frame->camera.cx = k(0, 2);
  frame->camera.fy = k(1, 1);
  frame->camera.cy = k(1, 2);
  frame->cam_from_world = JsonToRigid(j, path, what);
}

void ReadCameras(const std::string& path, ImagePair* pair) {
  REGNET_CHECK(IsFile(path)) << path << ": missing";
  json j;
  try {
    j = json::parse(ReadFile(path));
  } catch (const json::exception& e) {
    REGNET_THROW() << path << ": not valid JSON: " << e.what();
  }
  JsonToView(JsonMember(j, "v0", path, "cameras"), path, "v0", &pair->v0);
  JsonToView(JsonMember(j, "v1", path, "cameras"), path, "v1", &pair->v1);
  if (j.contains("cam1_from_cam0")) {
    const Rigid3d stored =
        JsonToRigid(j["cam1_from_cam0"], path, "cam1_from_cam0");
    const Rigid3d derived = pair->cam1_from_cam0();
    const double dr =
        (stored.rotation - derived.rotation).cwiseAbs().maxCoeff();
    const double dt =
        (stored.translation - derived.translation).cwiseAbs().maxCoeff();
    REGNET_CHECK(dr < kConsistencyTolerance &&
                 dt <
                     kConsistencyTolerance * (1.0 + derived.translation.norm()))
        << path << ": cam1_from_cam0 disagrees with v1.R,t * (v0.R,t)^-1";
  }
}

// cameras.json with one line per matrix row (json's dump() prints each number
// as the shortest decimal that reads back to the same double).
std::string FormatCameras(const json& cameras) {
  std::string out = "{\n";
  bool first_block = true;
  for (const auto& [block, value] : cameras.items()) {
    out += first_block ? "" : ",\n";
    first_block = false;
    out += "  " + json(block).dump() + ": {\n";
    bool first_key = true;
    for (const auto& [key, m] : value.items()) {
      out += first_key ? "" : ",\n";
      first_key = false;
      out += "    " + json(key).dump() + ": ";
      if (m.size() == 3 && m[0].is_array()) {
        out += "[" + m[0].dump() + ",\n          " + m[1].dump() +
               ",\n          " + m[2].dump() + "]";
      } else {
        out += m.dump();
      }
    }
    out += "\n  }";
  }
  return out + "\n}\n";
}

// ---------------------------------------------------------------- dataset

class DirectoryDataset : public PairDataset {
 public:
  explicit DirectoryDataset(std::string dir) : dir_(std::move(dir)) {
    REGNET_CHECK(IsDir(dir_)) << dir_ << ": not a directory";
    std::vector<std::pair<std::string, std::string>> entries;  // name, subdir
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dir_, ec)) {
      const std::string sub = entry.path().filename().string();
      if (sub.empty() || sub[0] == '.' || !IsDir(entry.path())) continue;
      if (!IsFile(entry.path() / kCamerasFile)) continue;
      entries.emplace_back(UnescapePairName(sub), sub);
    }
    REGNET_CHECK(!ec) << dir_ << ": cannot list: " << ec.message();
    REGNET_CHECK(!entries.empty())
        << dir_ << ": no pairs (expected subdirectories <pair>/" << kCamerasFile
        << ")";
    std::sort(entries.begin(), entries.end());
    for (size_t i = 0; i < entries.size(); ++i) {
      REGNET_CHECK(i == 0 || entries[i].first != entries[i - 1].first)
          << dir_ << ": subdirectories " << entries[i - 1].second << " and "
          << entries[i].second << " both name pair '" << entries[i].first
          << "'";
      names_.push_back(entries[i].first);
      subdirs_.push_back((fs::path(dir_) / entries[i].second).string());
    }
  }

  const std::string& path() const override { return dir_; }
  const std::vector<std::string>& PairNames() const override { return names_; }

  ImagePair ReadPair(size_t index) const override {
    REGNET_CHECK(index < names_.size())
        << dir_ << ": pair index " << index << " out of range ("
        << names_.size() << " pairs)";
    const fs::path sub(subdirs_[index]);
    ImagePair pair;
    pair.name = names_[index];
    ReadCameras((sub / kCamerasFile).string(), &pair);
    ReadView(sub, "v0", &pair.v0);
    ReadView(sub, "v1", &pair.v1);
    return pair;
  }

 private:
  static void ReadView(const fs::path& sub, const std::string& view,
                       Frame* frame) {
    frame->image = ReadRgbPng((sub / (view + ".png")).string());
    const std::string exr = (sub / (view + "_depth.exr")).string();
    const std::string png = (sub / (view + "_depth.png")).string();
    if (IsFile(exr)) {
      frame->depth = ReadDepthExr(exr, frame->image);
    } else {
      REGNET_CHECK(IsFile(png)) << exr << ": missing (and no " << view
                                << "_depth.png to fall back on)";
      frame->depth = ReadDepthPngMillimetres(png, frame->image);
    }
  }

  std::string dir_;
  std::vector<std::string> names_;
  std::vector<std::string> subdirs_;
};

// ---------------------------------------------------------------- writer

std::string NormalizedDir(const std::string& dir) {
  REGNET_CHECK(!dir.empty()) << "directory writer: empty output path";
  fs::path p = fs::path(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();  // "out/" -> "out"
  return p.string();
}

class DirectoryWriter : public PairWriter {
 public:
  DirectoryWriter(const std::string& dir, bool overwrite)
      : out_(NormalizedDir(dir)), overwrite_(overwrite) {
    const fs::path target(out_.path());
    std::error_code ec;
    if (fs::exists(target, ec)) {
      REGNET_CHECK(IsDir(target) &&
                   (overwrite || (fs::is_empty(target, ec) && !ec)))
          << out_.path()
          << (IsDir(target)
                  ? ": already exists (expected a new or empty directory)"
                  : ": exists and is not a directory");
    }
    if (target.has_parent_path())
      fs::create_directories(target.parent_path(), ec);
    REGNET_CHECK(fs::create_directory(out_.tmp_path(), ec) && !ec)
        << out_.path() << ": cannot create the output (its temporary "
        << out_.tmp_path() << ")" << (ec ? ": " + ec.message() : std::string());
  }

  void Write(const ImagePair& pair) override {
    const std::string escaped = EscapePairName(pair.name);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      REGNET_CHECK(!committed_) << out_.path() << ": Write after Commit";
      REGNET_CHECK(written_.insert(pair.name).second)
          << out_.path() << ": pair '" << pair.name << "' written twice";
    }
    const fs::path root(out_.tmp_path());
    const fs::path partial = root / ("." + escaped + ".partial");
    try {
      WritePairFiles(pair, partial);
      std::error_code ec;
      fs::rename(partial, root / escaped, ec);
      REGNET_CHECK(!ec) << (root / escaped).string()
                        << ": cannot rename: " << ec.message();
    } catch (...) {
      std::error_code ec;
      fs::remove_all(partial, ec);
      std::lock_guard<std::mutex> lock(mutex_);
      written_.erase(pair.name);
      throw;
    }
  }

  void Commit() override {
    std::lock_guard<std::mutex> lock(mutex_);
    REGNET_CHECK(!committed_) << out_.path() << ": committed twice";
    if (overwrite_) {
      out_.CommitReplacingDirectory();
    } else {
      out_.Commit();
    }
    committed_ = true;
  }

 private:
  void WritePairFiles(const ImagePair& pair, const fs::path& dir) const {
    const std::string what = out_.path() + ": pair '" + pair.name + "'";
    // Validate everything before touching the disk.
    const ImageF d0 = DepthToWrite(pair.v0, what + " v0");
    const ImageF d1 = DepthToWrite(pair.v1, what + " v1");
    const json cameras = {
        {"v0", ViewToJson(pair.v0, what + " v0")},
        {"v1", ViewToJson(pair.v1, what + " v1")},
        {"cam1_from_cam0",
         {{"R", MatrixToJson(pair.cam1_from_cam0().rotation)},
          {"t", VectorToJson(pair.cam1_from_cam0().translation)}}}};
    std::error_code ec;
    fs::remove_all(dir, ec);
    REGNET_CHECK(fs::create_directory(dir, ec) && !ec)
        << dir.string() << ": cannot create directory";
    WriteRgbPng((dir / "v0.png").string(), pair.v0.image);
    WriteRgbPng((dir / "v1.png").string(), pair.v1.image);
    WriteDepthExr((dir / "v0_depth.exr").string(), d0);
    WriteDepthExr((dir / "v1_depth.exr").string(), d1);
    WriteDepthPngMillimetres((dir / "v0_depth.png").string(), d0);
    WriteDepthPngMillimetres((dir / "v1_depth.png").string(), d1);
    // nlohmann prints the shortest decimal that reads back to the same double.
    WriteFileAtomic((dir / kCamerasFile).string(), FormatCameras(cameras));
  }

  AtomicOutput out_;
  // Replace an existing directory at Commit() (WriteOptions::overwrite).
  bool overwrite_ = false;
  std::mutex mutex_;
  std::set<std::string> written_;
  bool committed_ = false;
};

bool IsSafeByte(unsigned char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
         (c >= '0' && c <= '9') || c == '_' || c == '.' || c == '-';
}

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

}  // namespace

std::string EscapePairName(const std::string& name) {
  REGNET_CHECK(!name.empty()) << "directory format: empty pair name";
  static const char* kHex = "0123456789ABCDEF";
  std::string out;
  for (size_t i = 0; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    if (IsSafeByte(c) && !(i == 0 && c == '.')) {
      out.push_back(static_cast<char>(c));
    } else {
      out.push_back('%');
      out.push_back(kHex[c >> 4]);
      out.push_back(kHex[c & 15]);
    }
  }
  return out;
}

std::string UnescapePairName(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && HexValue(s[i + 1]) >= 0 &&
        HexValue(s[i + 2]) >= 0) {
      out.push_back(
          static_cast<char>(HexValue(s[i + 1]) * 16 + HexValue(s[i + 2])));
      i += 2;
    } else {
      out.push_back(s[i]);
    }
  }
  return out;
}

std::unique_ptr<PairDataset> OpenDirectoryDataset(const std::string& dir) {
  return std::make_unique<DirectoryDataset>(dir);
}

std::unique_ptr<PairWriter> CreateDirectoryWriter(const std::string& dir,
                                                  const WriteOptions& options) {
  options.Check();
  return std::make_unique<DirectoryWriter>(dir, options.overwrite);
}

}  // namespace regnet
