#include "tools/info_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/util/check.h"
#include "core/util/parallel.h"
#include "loaders/io/dataset.h"
#include "tools/command_util.h"
#include "tools/commands.h"

namespace regnet {
namespace {

struct DepthStats {
  double valid_fraction = 0;
  float min = 0;  // over valid pixels; 0 when none
  float max = 0;
};

DepthStats ComputeDepthStats(const ImageF& depth) {
  DepthStats s;
  if (depth.empty()) return s;
  size_t valid = 0;
  float lo = std::numeric_limits<float>::infinity(), hi = 0;
  for (size_t i = 0; i < depth.size(); ++i) {
    const float d = depth.data()[i];
    if (d > 0) {
      ++valid;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  }
  s.valid_fraction = static_cast<double>(valid) / depth.size();
  if (valid > 0) {
    s.min = lo;
    s.max = hi;
  }
  return s;
}

struct PairInfo {
  std::string name;
  int width = 0;
  int height = 0;
  PinholeCamera camera;  // v0's
  DepthStats depth0, depth1;
  double rotation_deg = 0;  // of cam1_from_cam0
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

double RotationAngleDeg(const Eigen::Matrix3d& r) {
  const double c = std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

PairInfo Describe(const ImagePair& pair) {
  PairInfo info;
  info.name = pair.name;
  // Without decoded pixels (PairDataset::ReadPairGeometry) the depth has the
  // image's size.
  const bool pixels = !pair.v0.image.empty();
  info.width = pixels ? pair.v0.image.width() : pair.v0.depth.width();
  info.height = pixels ? pair.v0.image.height() : pair.v0.depth.height();
  info.camera = pair.v0.camera;
  info.depth0 = ComputeDepthStats(pair.v0.depth);
  info.depth1 = ComputeDepthStats(pair.v1.depth);
  const Rigid3d motion = pair.cam1_from_cam0();
  info.rotation_deg = RotationAngleDeg(motion.rotation);
  info.translation = motion.translation;
  return info;
}

std::string DepthText(const DepthStats& s) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "%5.1f%% [%.3g, %.3g]",
                100 * s.valid_fraction, s.min, s.max);
  return buf;
}

void PrintJson(const std::vector<PairInfo>& infos) {
  nlohmann::json pairs = nlohmann::json::array();
  for (const PairInfo& p : infos) {
    pairs.push_back(
        {{"name", p.name},
         {"width", p.width},
         {"height", p.height},
         {"fx", p.camera.fx},
         {"fy", p.camera.fy},
         {"cx", p.camera.cx},
         {"cy", p.camera.cy},
         {"valid_depth_fraction", p.depth0.valid_fraction},
         {"rotation_deg", p.rotation_deg},
         {"translation",
          {p.translation.x(), p.translation.y(), p.translation.z()}}});
  }
  std::printf("%s\n", nlohmann::json{{"pairs", pairs}}.dump(2).c_str());
}

void PrintTable(const std::string& path, const std::vector<PairInfo>& infos) {
  const int n = static_cast<int>(infos.size());
  std::printf("%s: %d pairs\n", path.c_str(), n);
  std::printf("%-28s %-9s %-36s %-24s %-24s %8s  %s\n", "pair", "size",
              "v0 intrinsics fx fy cx cy", "v0 depth valid [range]",
              "v1 depth valid [range]", "rot deg",
              "translation (cam1_from_cam0)");
  double sum_valid = 0, sum_rot = 0, max_rot = 0, sum_t = 0;
  float depth_lo = std::numeric_limits<float>::infinity(), depth_hi = 0;
  for (const PairInfo& p : infos) {
    char intr[64], size[24];
    std::snprintf(size, sizeof(size), "%dx%d", p.width, p.height);
    std::snprintf(intr, sizeof(intr), "%.2f %.2f %.2f %.2f", p.camera.fx,
                  p.camera.fy, p.camera.cx, p.camera.cy);
    std::printf("%-28s %-9s %-36s %-24s %-24s %8.3f  [%.4f %.4f %.4f]\n",
                p.name.c_str(), size, intr, DepthText(p.depth0).c_str(),
                DepthText(p.depth1).c_str(), p.rotation_deg, p.translation.x(),
                p.translation.y(), p.translation.z());
    sum_valid += p.depth0.valid_fraction + p.depth1.valid_fraction;
    sum_rot += p.rotation_deg;
    max_rot = std::max(max_rot, p.rotation_deg);
    sum_t += p.translation.norm();
    for (const DepthStats* s : {&p.depth0, &p.depth1}) {
      if (s->valid_fraction > 0) {
        depth_lo = std::min(depth_lo, s->min);
        depth_hi = std::max(depth_hi, s->max);
      }
    }
  }
  if (n > 0) {
    std::printf(
        "total: %d pairs, mean valid depth %.1f%% (range [%.3g, %.3g]), "
        "rotation mean %.3f deg max %.3f deg, mean |t| %.4f\n",
        n, 100 * sum_valid / (2 * n), depth_hi > 0 ? depth_lo : 0.f, depth_hi,
        sum_rot / n, max_rot, sum_t / n);
  } else {
    std::printf("total: 0 pairs\n");
  }
}

}  // namespace

void InfoCommandOptions::Check() const {
  REGNET_CHECK(!path.empty()) << "the dataset PATH is required";
  CheckInRange("--jobs", jobs, kJobsRange);
  CheckDatasetOptions(dataset);
}

void InfoCommand(const InfoCommandOptions& options) {
  options.Check();
  auto dataset = OpenDataset(options.path, options.dataset);
  const int n = static_cast<int>(dataset->NumPairs());
  std::vector<PairInfo> infos(n);
  ParallelFor(n, options.jobs, [&](int i) {
    infos[i] = Describe(dataset->ReadPairGeometry(i));
  });
  if (options.json) {
    PrintJson(infos);
  } else {
    PrintTable(dataset->path(), infos);
  }
}

int RunInfo(int argc, char** argv) {
  CLI::App app{
      "Print the pairs of a dataset (DeMoN .h5, TUM RGB-D directory or "
      "converted directory): image size, v0's intrinsics, valid depth "
      "fraction and range of both views, and the ground-truth motion "
      "cam1_from_cam0 (rotation angle and translation); then totals. "
      "--json prints {\"pairs\": [{\"name\", \"width\", \"height\", "
      "\"fx\", \"fy\", \"cx\", \"cy\", \"valid_depth_fraction\", "
      "\"rotation_deg\", \"translation\": [x, y, z]}, ...]} where the "
      "intrinsics and valid_depth_fraction are v0's "
      "(the source view, whose depth is warped).",
      "regnet info"};
  InfoCommandOptions options;
  app.add_option("path", options.path, "dataset file or directory")->required();
  app.add_flag("--json", options.json, "machine-readable output on stdout");
  AddIntOption(app, "--jobs", &options.jobs, "decoding threads", kJobsRange);
  AddDatasetOptions(app, &options.dataset);
  return RunCommand(app, argc, argv, [&]() {
    InfoCommand(options);
    return 0;
  });
}

}  // namespace regnet
