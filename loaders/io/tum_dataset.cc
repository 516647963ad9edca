#include "loaders/io/tum_dataset.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <sstream>
#include <utility>
#include <vector>

#include "core/util/check.h"
#include "core/util/file_util.h"

namespace regnet {
namespace {
namespace fs = std::filesystem;

// The benchmark's association window (associate.py's default max_difference).
constexpr double kMaxDepthOffset = 0.02;
// An explicit pair timestamp selects the rgb frame within this many seconds.
constexpr double kPairTimestampTolerance = 1e-3;
// TUM depth PNGs store metres * 5000.
constexpr double kDepthScale = 1.0 / 5000.0;

// One non-comment line of a TUM list file, split at white space.
struct Line {
  int number = 0;
  std::vector<std::string> tokens;
  std::string text;
};

std::vector<Line> ReadLines(const std::string& path) {
  CheckRegularFile(path);
  std::ifstream file(path);
  REGNET_CHECK(file) << path << ": cannot open for reading";
  std::vector<Line> lines;
  std::string text;
  int number = 0;
  while (std::getline(file, text)) {
    ++number;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    std::istringstream ss(text);
    Line line;
    line.number = number;
    line.text = text;
    std::string token;
    while (ss >> token) line.tokens.push_back(token);
    if (line.tokens.empty() || line.tokens[0][0] == '#') continue;
    lines.push_back(std::move(line));
  }
  REGNET_CHECK(!file.bad()) << path << ": read error";
  return lines;
}

// Parses a finite number occupying the whole token; false when it is not one.
bool ParseDouble(const std::string& token, double* value) {
  const char* begin = token.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (end == begin || *end != '\0' || errno == ERANGE || !std::isfinite(v)) {
    return false;
  }
  *value = v;
  return true;
}

std::string Where(const std::string& path, const Line& line) {
  return path + ":" + std::to_string(line.number);
}

// Checks that timestamps increase strictly from line to line.
template <typename Entry>
void CheckIncreasing(const std::string& path, const Line& line, double t,
                     const std::vector<Entry>& previous) {
  REGNET_CHECK(previous.empty() || t > previous.back().t)
      << Where(path, line)
      << ": expected timestamps that increase line by line, "
      << "got " << line.tokens[0] << " after " << previous.back().stamp;
}

struct ImageEntry {
  double t = 0.0;
  std::string stamp;  // as spelled in the file
  std::string file;   // relative to the sequence directory
};

std::vector<ImageEntry> ReadImageList(const std::string& path) {
  std::vector<ImageEntry> entries;
  for (const Line& line : ReadLines(path)) {
    ImageEntry e;
    REGNET_CHECK(line.tokens.size() == 2 && ParseDouble(line.tokens[0], &e.t))
        << Where(path, line) << ": expected 'timestamp filename', got '"
        << line.text << "'";
    CheckIncreasing(path, line, e.t, entries);
    e.stamp = line.tokens[0];
    e.file = line.tokens[1];
    entries.push_back(std::move(e));
  }
  return entries;
}

struct PoseEntry {
  double t = 0.0;
  std::string stamp;  // as spelled in the file
  Eigen::Vector3d translation;
  Eigen::Quaterniond rotation;
};

std::vector<PoseEntry> ReadGroundTruth(const std::string& path) {
  std::vector<PoseEntry> poses;
  for (const Line& line : ReadLines(path)) {
    double v[8];
    bool ok = line.tokens.size() == 8;
    for (int i = 0; ok && i < 8; ++i) ok = ParseDouble(line.tokens[i], &v[i]);
    REGNET_CHECK(ok)
        << Where(path, line)
        << ": expected 'timestamp tx ty tz qx qy qz qw' (8 numbers), "
        << "got '" << line.text << "'";
    PoseEntry p;
    p.t = v[0];
    p.stamp = line.tokens[0];
    CheckIncreasing(path, line, p.t, poses);
    p.translation = Eigen::Vector3d(v[1], v[2], v[3]);
    p.rotation = Eigen::Quaterniond(v[7], v[4], v[5], v[6]);  // w, x, y, z
    const double norm = p.rotation.norm();
    // The benchmark prints 4 decimals, so norms are off by ~1e-4; far from 1
    // means the columns are not a quaternion.
    REGNET_CHECK(std::abs(norm - 1.0) < 1e-2)
        << Where(path, line)
        << ": expected a unit quaternion qx qy qz qw, got norm " << norm;
    p.rotation.normalize();
    poses.push_back(std::move(p));
  }
  return poses;
}

// world_from_cam at time t (linear translation, slerp rotation); false when t
// lies outside the ground-truth span.
bool InterpolatePose(const std::vector<PoseEntry>& poses, double t,
                     Rigid3d* world_from_cam) {
  if (poses.empty() || t < poses.front().t || t > poses.back().t) return false;
  const auto upper = std::lower_bound(
      poses.begin(), poses.end(), t,
      [](const PoseEntry& p, double time) { return p.t < time; });
  // upper->t >= t; equality returns the sample itself, bit for bit.
  if (upper->t == t) {
    *world_from_cam =
        Rigid3d(upper->rotation.toRotationMatrix(), upper->translation);
    return true;
  }
  const PoseEntry& b = *upper;
  const PoseEntry& a = *(upper - 1);
  const double s = (t - a.t) / (b.t - a.t);
  const Eigen::Vector3d translation =
      (1.0 - s) * a.translation + s * b.translation;
  // Eigen's slerp takes the shorter arc (q and -q are the same rotation).
  const Eigen::Quaterniond rotation =
      a.rotation.slerp(s, b.rotation).normalized();
  *world_from_cam = Rigid3d(rotation.toRotationMatrix(), translation);
  return true;
}

struct TumFrame {
  std::string stamp;
  double t = 0.0;
  std::string rgb_file;    // absolute
  std::string depth_file;  // absolute; empty: no depth within 20 ms
  Rigid3d cam_from_world;
};

class TumDataset : public PairDataset {
 public:
  TumDataset(std::string dir, PinholeCamera camera,
             std::vector<TumFrame> frames,
             std::vector<std::pair<size_t, size_t>> pairs)
      : dir_(std::move(dir)),
        camera_(camera),
        frames_(std::move(frames)),
        pairs_(std::move(pairs)) {
    for (const auto& [i, j] : pairs_) {
      names_.push_back(frames_[i].stamp + "_" + frames_[j].stamp);
    }
  }

  const std::string& path() const override { return dir_; }
  const std::vector<std::string>& PairNames() const override { return names_; }

  ImagePair ReadPair(size_t index) const override {
    REGNET_CHECK(index < pairs_.size())
        << dir_ << ": pair index " << index << " out of range ("
        << pairs_.size() << " pairs)";
    ImagePair pair;
    pair.name = names_[index];
    pair.v0 = ReadFrame(frames_[pairs_[index].first]);
    pair.v1 = ReadFrame(frames_[pairs_[index].second]);
    return pair;
  }

 private:
  Frame ReadFrame(const TumFrame& f) const {
    Frame frame;
    REGNET_CHECK(IsFile(f.rgb_file))
        << f.rgb_file << ": missing (listed in rgb.txt)";
    const cv::Mat bgr = cv::imread(f.rgb_file, cv::IMREAD_COLOR);
    REGNET_CHECK(!bgr.empty() && bgr.type() == CV_8UC3)
        << f.rgb_file << ": cannot read as an 8-bit colour image";
    frame.image = ImageRgb8(bgr.cols, bgr.rows, 3);
    cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, frame.image.data());
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    REGNET_CHECK(rgb.data == frame.image.data())
        << "internal: cvtColor reallocated";

    frame.depth = ImageF(bgr.cols, bgr.rows, 1, 0.0f);
    if (!f.depth_file.empty()) {
      REGNET_CHECK(IsFile(f.depth_file))
          << f.depth_file << ": missing (listed in depth.txt)";
      const cv::Mat raw = cv::imread(f.depth_file, cv::IMREAD_UNCHANGED);
      REGNET_CHECK(!raw.empty())
          << f.depth_file << ": cannot read the depth image";
      REGNET_CHECK(raw.type() == CV_16UC1)
          << f.depth_file << ": expected a single-channel 16-bit depth PNG";
      REGNET_CHECK(raw.cols == bgr.cols && raw.rows == bgr.rows)
          << f.depth_file << ": depth is " << raw.cols << "x" << raw.rows
          << " but the colour image " << f.rgb_file << " is " << bgr.cols << "x"
          << bgr.rows;
      for (int y = 0; y < raw.rows; ++y) {
        const uint16_t* row = raw.ptr<uint16_t>(y);
        for (int x = 0; x < raw.cols; ++x) {
          frame.depth.at(x, y) = static_cast<float>(row[x] * kDepthScale);
        }
      }
    }
    frame.camera = camera_;
    frame.cam_from_world = f.cam_from_world;
    return frame;
  }

  std::string dir_;
  PinholeCamera camera_;
  std::vector<TumFrame> frames_;
  std::vector<std::pair<size_t, size_t>> pairs_;
  std::vector<std::string> names_;
};

// Index of the entry nearest to t (entries sorted by t, non-empty).
size_t Nearest(const std::vector<ImageEntry>& entries, double t) {
  const auto it = std::lower_bound(
      entries.begin(), entries.end(), t,
      [](const ImageEntry& e, double time) { return e.t < time; });
  if (it == entries.begin()) return 0;
  if (it == entries.end()) return entries.size() - 1;
  const size_t i = it - entries.begin();
  return (it->t - t) < (t - entries[i - 1].t) ? i : i - 1;
}

std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream ss(s);
  while (std::getline(ss, part, sep)) parts.push_back(part);
  if (!s.empty() && s.back() == sep) parts.push_back("");
  return parts;
}

}  // namespace

PinholeCamera TumCamera(const std::string& dir, const std::string& intrinsics) {
  double fx, fy, cx, cy;
  if (!intrinsics.empty()) {
    const std::vector<std::string> parts = Split(intrinsics, ',');
    double v[4];
    bool ok = parts.size() == 4;
    for (int i = 0; ok && i < 4; ++i) ok = ParseDouble(Trim(parts[i]), &v[i]);
    REGNET_CHECK(ok && v[0] > 0 && v[1] > 0)
        << "TUM intrinsics: expected 'fx,fy,cx,cy' (four numbers, fx, fy > 0), "
           "got '"
        << intrinsics << "'";
    fx = v[0];
    fy = v[1];
    cx = v[2];
    cy = v[3];
  } else {
    // The innermost path component naming a Freiburg camera decides.
    const std::regex pattern("(^|[^a-z0-9])(fr|freiburg)([123])([^0-9]|$)",
                             std::regex::icase);
    const fs::path path = fs::absolute(fs::path(dir)).lexically_normal();
    std::vector<std::string> components;
    for (const auto& c : path) components.push_back(c.string());
    int camera = 0;
    for (auto it = components.rbegin(); it != components.rend() && !camera;
         ++it) {
      std::smatch m;
      if (std::regex_search(*it, m, pattern)) camera = m[3].str()[0] - '0';
    }
    REGNET_CHECK(camera != 0)
        << dir
        << ": cannot tell the TUM camera (fr1, fr2 or fr3) from the path; "
        << "give the intrinsics as 'fx,fy,cx,cy'";
    if (camera == 3) {
      fx = 535.4, fy = 539.2, cx = 320.1, cy = 247.6;
    } else {
      fx = 525.0, fy = 525.0, cx = 319.5, cy = 239.5;
    }
  }
  PinholeCamera c;
  c.fx = fx;
  c.fy = fy;
  // Pixel-index principal point (TUM, ROS) -> continuous coordinates
  // (camera.h).
  c.cx = cx + 0.5;
  c.cy = cy + 0.5;
  return c;
}

std::unique_ptr<PairDataset> OpenTumDataset(const std::string& dir,
                                            const DatasetOptions& options) {
  options.Check();
  REGNET_CHECK(IsDir(dir)) << dir << ": not a directory";
  const fs::path root(dir);
  const std::string rgb_path = (root / "rgb.txt").string();
  const std::string depth_path = (root / "depth.txt").string();
  const std::string gt_path = (root / "groundtruth.txt").string();
  for (const std::string& p : {rgb_path, depth_path, gt_path}) {
    REGNET_CHECK(IsFile(p))
        << p << ": missing (a TUM RGB-D sequence has rgb.txt, depth.txt and "
        << "groundtruth.txt)";
  }
  const PinholeCamera camera = TumCamera(dir, options.tum_intrinsics);
  const std::vector<ImageEntry> rgb = ReadImageList(rgb_path);
  const std::vector<ImageEntry> depth = ReadImageList(depth_path);
  const std::vector<PoseEntry> poses = ReadGroundTruth(gt_path);
  REGNET_CHECK(!rgb.empty()) << rgb_path << ": no images listed";
  REGNET_CHECK(!poses.empty()) << gt_path << ": no poses listed";

  // All rgb frames; kept[i] is the index into `frames` or -1 when dropped.
  std::vector<TumFrame> frames;
  std::vector<long> kept(rgb.size(), -1);
  for (size_t i = 0; i < rgb.size(); ++i) {
    TumFrame f;
    f.stamp = rgb[i].stamp;
    f.t = rgb[i].t;
    f.rgb_file = (root / rgb[i].file).string();
    if (!depth.empty()) {
      const ImageEntry& d = depth[Nearest(depth, f.t)];
      if (std::abs(d.t - f.t) <= kMaxDepthOffset) {
        f.depth_file = (root / d.file).string();
      }
    }
    Rigid3d world_from_cam;
    if (!InterpolatePose(poses, f.t, &world_from_cam)) continue;
    f.cam_from_world = world_from_cam.Inverse();
    kept[i] = static_cast<long>(frames.size());
    frames.push_back(std::move(f));
  }

  std::vector<std::pair<size_t, size_t>> pairs;
  if (options.tum_pairs.empty()) {
    const size_t stride = static_cast<size_t>(options.tum_stride);
    for (size_t i = 0; i + stride < frames.size(); ++i) {
      pairs.emplace_back(i, i + stride);
    }
    REGNET_CHECK(!pairs.empty())
        << dir << ": stride " << stride << " leaves no pairs among "
        << frames.size() << " frames with ground truth (" << rgb.size()
        << " listed in rgb.txt)";
  } else {
    const auto frame_at = [&](const std::string& token,
                              const std::string& item) -> size_t {
      double t;
      REGNET_CHECK(ParseDouble(token, &t))
          << "TUM pairs: expected 't0:t1' with rgb timestamps, got '" << item
          << "'";
      const size_t i = Nearest(rgb, t);
      REGNET_CHECK(std::abs(rgb[i].t - t) <= kPairTimestampTolerance)
          << rgb_path << ": no rgb frame at timestamp " << token << " (pair '"
          << item << "')";
      REGNET_CHECK(kept[i] >= 0)
          << gt_path << ": rgb timestamp " << rgb[i].stamp
          << " lies outside the "
          << "ground-truth span [" << poses.front().stamp << ", "
          << poses.back().stamp << "] (pair '" << item << "')";
      return static_cast<size_t>(kept[i]);
    };
    for (const std::string& raw : Split(options.tum_pairs, ',')) {
      const std::string item = Trim(raw);
      const std::vector<std::string> ts = Split(item, ':');
      REGNET_CHECK(ts.size() == 2)
          << "TUM pairs: expected 't0:t1' with rgb timestamps, got '" << item
          << "'";
      const std::pair<size_t, size_t> p(frame_at(Trim(ts[0]), item),
                                        frame_at(Trim(ts[1]), item));
      REGNET_CHECK(std::find(pairs.begin(), pairs.end(), p) == pairs.end())
          << "TUM pairs: pair '" << item << "' is listed twice";
      pairs.push_back(p);
    }
  }
  return std::make_unique<TumDataset>(dir, camera, std::move(frames),
                                      std::move(pairs));
}

std::vector<TumPose> ReadTumTrajectory(const std::string& path) {
  std::vector<TumPose> poses;
  for (const PoseEntry& p : ReadGroundTruth(path)) {
    poses.push_back(
        {p.stamp, p.t, Rigid3d(p.rotation.toRotationMatrix(), p.translation)});
  }
  return poses;
}

void WriteTumTrajectory(const std::vector<TumPose>& poses,
                        const std::string& path) {
  std::ostringstream text;
  text << "# timestamp tx ty tz qx qy qz qw (world_from_cam)\n";
  for (const TumPose& p : poses) {
    REGNET_CHECK(!p.timestamp.empty() &&
                 p.timestamp.find_first_of(" \t\r\n#") == std::string::npos)
        << path << ": timestamp '" << p.timestamp
        << "' is empty or holds white space or '#'";
    Eigen::Quaterniond q(p.world_from_cam.rotation);
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();  // the same rotation
    const Eigen::Vector3d& t = p.world_from_cam.translation;
    char line[256];
    std::snprintf(line, sizeof(line), " %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n",
                  t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
    text << p.timestamp << line;
  }
  WriteFileAtomic(path, text.str());
}

}  // namespace regnet
