#include "loaders/synth/synth_generator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/util/check.h"
#include "loaders/synth/cpu_dispatch.h"
#include "loaders/synth/synth_kernels.h"

namespace regnet {

namespace {

// Sub-streams of the run seed: one for the texture bank, one for the pairs.
constexpr uint64_t kBankStream = 1;
constexpr uint64_t kPairStream = 2;

double MedianDepth(const ImageF& depth, double* near_fraction, double near) {
  std::vector<float> valid;
  valid.reserve(depth.size());
  int close = 0;
  for (float d : depth.vector()) {
    if (d > 0.0f) {
      valid.push_back(d);
      if (d < near) ++close;
    }
  }
  if (valid.empty()) {
    *near_fraction = 1.0;
    return 0.0;
  }
  *near_fraction =
      static_cast<double>(close) / static_cast<double>(depth.size());
  const size_t mid = valid.size() / 2;
  std::nth_element(valid.begin(), valid.begin() + mid, valid.end());
  return valid[mid];
}

}  // namespace

void SynthOptions::Check() const {
  REGNET_CHECK(width >= 8 && height >= 8 && width <= 8192 && height <= 8192)
      << "synthetic image size must be in [8, 8192] per side, got " << width
      << "x" << height;
  REGNET_CHECK(focal_fraction > 0.05 && focal_fraction < 20)
      << "focal fraction must be in (0.05, 20), got " << focal_fraction;
  motion.Check();
  scene.Check();
  textures.Check();
  photometric.Check();
  render.Check();
  REGNET_CHECK(min_covisible >= 0 && min_covisible < 1)
      << "minimum co-visible fraction must be in [0, 1), got " << min_covisible;
  REGNET_CHECK(covisible_depth_tolerance > 0)
      << "co-visibility depth tolerance must be > 0";
  REGNET_CHECK(preview_divisor >= 1) << "preview divisor must be >= 1";
  REGNET_CHECK(max_scene_attempts >= 1) << "scene attempts must be >= 1";
}

PinholeCamera SynthOptions::Camera() const {
  PinholeCamera camera;
  camera.fx = camera.fy = focal_fraction * width;
  camera.cx = 0.5 * width;
  camera.cy = 0.5 * height;
  return camera;
}

double CovisibleFraction(const Frame& v0, const Frame& v1,
                         double depth_tolerance) {
  const ImageF& d0 = v0.depth;
  const ImageF& d1 = v1.depth;
  REGNET_CHECK(!d0.empty() && !d1.empty())
      << "co-visibility needs the depth of both views";
  const Rigid3d cam1_from_cam0 =
      v1.cam_from_world * v0.cam_from_world.Inverse();
  const Eigen::Matrix3d m = cam1_from_cam0.rotation * v0.camera.KInverse();
  const Eigen::Vector3d& t = cam1_from_cam0.translation;
  const PinholeCamera& c1 = v1.camera;
  const int w1 = d1.width(), h1 = d1.height();
  int64_t covisible = 0;
  // With AVX2 the kernel takes columns [0, first_x) of every row, four at a
  // time with the same arithmetic; the loop below does the rest.
  int first_x = 0;
#if defined(REGNET_HAVE_AVX2_PATHS)
  if (UseAvx2()) {
    synth_internal::CovisibilityProblem problem;
    problem.depth0 = d0.data();
    problem.width0 = d0.width();
    problem.height0 = d0.height();
    problem.depth1 = d1.data();
    problem.width1 = w1;
    problem.height1 = h1;
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) problem.m[k][c] = m(k, c);
      problem.t[k] = t[k];
    }
    problem.camera1 = c1;
    problem.tolerance = depth_tolerance;
    covisible = synth_internal::CountCovisibleAvx2(problem);
    first_x = d0.width() / 4 * 4;
  }
#endif
  for (int y = 0; y < d0.height(); ++y) {
    for (int x = first_x; x < d0.width(); ++x) {
      const double z = d0.at(x, y);
      if (!(z > 0.0)) continue;
      const Eigen::Vector3d p =
          z * (m * Eigen::Vector3d(x + 0.5, y + 0.5, 1.0)) + t;
      if (p.z() <= 1e-9) continue;
      const double u = c1.fx * p.x() / p.z() + c1.skew * p.y() / p.z() + c1.cx;
      const double v = c1.fy * p.y() / p.z() + c1.cy;
      if (!(u >= 0.0 && v >= 0.0 && u < w1 && v < h1)) continue;
      const float z1 = d1.at(static_cast<int>(u), static_cast<int>(v));
      if (z1 > 0.0f && std::abs(p.z() - z1) <= depth_tolerance * p.z())
        ++covisible;
    }
  }
  return static_cast<double>(covisible) / static_cast<double>(d0.size());
}

SynthGenerator::SynthGenerator(uint64_t seed, const SynthOptions& options)
    : seed_(seed),
      options_(options),
      bank_(SynthRandom::Mix(seed, kBankStream), options.textures) {
  options_.Check();
}

std::string SynthGenerator::PairName(int64_t index) {
  char name[32];
  std::snprintf(name, sizeof(name), "synth_%08lld",
                static_cast<long long>(index));
  return name;
}

ImagePair SynthGenerator::Generate(int64_t index, SynthPairInfo* info) const {
  REGNET_CHECK(index >= 0) << "synthetic pair index must be >= 0, got "
                           << index;
  SynthRandom rng(SynthRandom::Mix(SynthRandom::Mix(seed_, kPairStream),
                                   static_cast<uint64_t>(index)));
  const PinholeCamera camera = options_.Camera();
  const int pw = std::max(4, options_.width / options_.preview_divisor);
  const int ph = std::max(4, options_.height / options_.preview_divisor);
  const PinholeCamera preview_camera =
      camera.Scaled(static_cast<double>(pw) / options_.width,
                    static_cast<double>(ph) / options_.height);
  SynthPairInfo local_info;
  for (int scene_attempt = 1; scene_attempt <= options_.max_scene_attempts;
       ++scene_attempt) {
    local_info.scene_attempts = scene_attempt;
    const SynthScene scene = SampleSynthScene(options_.scene, bank_, rng);
    const SynthRenderer renderer(scene, bank_, options_.render);
    for (int view_attempt = 0; view_attempt < 4; ++view_attempt) {
      Frame p0;
      if (!SampleFirstCamera(scene, options_.motion, rng, &p0.cam_from_world))
        break;
      p0.camera = preview_camera;
      p0.depth =
          renderer.RenderDepth(preview_camera, p0.cam_from_world, pw, ph);
      double near_fraction = 0.0;
      const double median = MedianDepth(p0.depth, &near_fraction, 0.3);
      // A view filled by something right in front of the lens teaches nothing.
      if (median <= 0.0 || near_fraction > 0.3) {
        ++local_info.rejected_poses;
        continue;
      }
      for (int motion_attempt = 0; motion_attempt < 8; ++motion_attempt) {
        Frame p1;
        p1.camera = preview_camera;
        if (!SampleSecondCamera(scene, p0.cam_from_world, median,
                                options_.motion, rng, &p1.cam_from_world)) {
          ++local_info.rejected_poses;
          continue;
        }
        p1.depth =
            renderer.RenderDepth(preview_camera, p1.cam_from_world, pw, ph);
        if (CovisibleFraction(p0, p1, options_.covisible_depth_tolerance) <
            options_.min_covisible) {
          ++local_info.rejected_poses;
          continue;
        }
        const PhotometricParams photometric0 =
            PhotometricParams::Sample(options_.photometric, rng);
        const PhotometricParams photometric1 =
            PhotometricParams::Sample(options_.photometric, rng);
        ImagePair pair;
        pair.name = PairName(index);
        pair.v0 = renderer.Render(camera, p0.cam_from_world, options_.width,
                                  options_.height, photometric0);
        pair.v1 = renderer.Render(camera, p1.cam_from_world, options_.width,
                                  options_.height, photometric1);
        // The preview is a screen; the criterion is enforced at full size.
        local_info.covisible = CovisibleFraction(
            pair.v0, pair.v1, options_.covisible_depth_tolerance);
        if (local_info.covisible < options_.min_covisible) {
          ++local_info.rejected_poses;
          continue;
        }
        if (info) *info = local_info;
        return pair;
      }
    }
  }
  REGNET_THROW() << "synthetic pair " << index
                 << ": no pose pair with at least "
                 << options_.min_covisible * 100 << " % co-visible pixels in "
                 << options_.max_scene_attempts << " scenes (motion preset '"
                 << options_.motion.name << "')";
}

}  // namespace regnet
