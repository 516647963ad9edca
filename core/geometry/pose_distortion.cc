#include "core/geometry/pose_distortion.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "core/util/check.h"

namespace regnet {
namespace {

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

uint64_t Fnv1a64(const std::string& s) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::vector<std::string> SplitComma(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) parts.push_back(item);
  if (!text.empty() && text.back() == ',') parts.push_back("");
  return parts;
}

double ParseDouble(const std::string& s, const std::string& text) {
  size_t pos = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  REGNET_CHECK(pos > 0 && pos == s.size())
      << "distortion '" << text << "': '" << s << "' is not a number";
  return v;
}

uint64_t ParseSeed(const std::string& s, const std::string& text) {
  size_t pos = 0;
  unsigned long long v = 0;
  try {
    v = std::stoull(s, &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  REGNET_CHECK(pos > 0 && pos == s.size() && s[0] != '-')
      << "distortion '" << text << "': seed '" << s
      << "' is not a non-negative integer";
  return v;
}

}  // namespace

const char* DistortionPresetName(DistortionPreset preset) {
  return preset == DistortionPreset::kPaper ? "paper" : "wide";
}

DistortionPreset ParseDistortionPreset(const std::string& name) {
  if (name == "paper") return DistortionPreset::kPaper;
  if (name == "wide") return DistortionPreset::kWide;
  REGNET_THROW() << "distortion preset must be paper or wide, got '" << name
                 << "'";
}

DistortionOptions DistortionOptions::Preset(DistortionPreset preset,
                                            uint64_t seed) {
  DistortionOptions o;  // the paper preset
  if (preset == DistortionPreset::kWide) {
    o.max_rotation_deg = 20.0;
    o.max_translation_ratio = 0.25;
  }
  o.seed = seed;
  return o;
}

DistortionOptions DistortionOptions::Paper(uint64_t seed) {
  return Preset(DistortionPreset::kPaper, seed);
}

DistortionOptions DistortionOptions::Wide(uint64_t seed) {
  return Preset(DistortionPreset::kWide, seed);
}

DistortionOptions DistortionOptions::Parse(const std::string& text) {
  const std::vector<std::string> parts = SplitComma(text);
  REGNET_CHECK(!parts.empty() && parts.size() <= 3)
      << "distortion '" << text
      << "': expected paper, wide, paper,SEED, wide,SEED or A_DEG,B[,SEED]";
  DistortionOptions o;
  if (parts[0] == "paper" || parts[0] == "wide") {
    REGNET_CHECK(parts.size() <= 2)
        << "distortion '" << text << "': a preset takes at most a seed";
    const uint64_t seed = parts.size() == 2 ? ParseSeed(parts[1], text) : 0;
    o = Preset(ParseDistortionPreset(parts[0]), seed);
  } else {
    REGNET_CHECK(parts.size() >= 2) << "distortion '" << text
                                    << "': expected A_DEG,B[,SEED] (e.g. "
                                       "10,0.1,7) or a preset (paper, wide)";
    o.max_rotation_deg = ParseDouble(parts[0], text);
    o.max_translation_ratio = ParseDouble(parts[1], text);
    o.seed = parts.size() == 3 ? ParseSeed(parts[2], text) : 0;
  }
  o.Check();
  return o;
}

std::string DistortionOptions::ToString() const {
  char buffer[128];
  std::snprintf(buffer, sizeof(buffer), "a=%gdeg b=%g seed=%llu",
                max_rotation_deg, max_translation_ratio,
                static_cast<unsigned long long>(seed));
  return buffer;
}

void DistortionOptions::Check() const {
  REGNET_CHECK(std::isfinite(max_rotation_deg) && max_rotation_deg >= 0.0 &&
               max_rotation_deg <= 180.0)
      << "distortion: rotation bound must be in [0, 180] deg, got "
      << max_rotation_deg;
  REGNET_CHECK(std::isfinite(max_translation_ratio) &&
               max_translation_ratio >= 0.0)
      << "distortion: translation ratio must be finite and >= 0, got "
      << max_translation_ratio;
}

uint64_t TrialSeed(uint64_t seed, const std::string& pair_name, int trial) {
  uint64_t h = SplitMix64(seed);
  h = SplitMix64(h ^ Fnv1a64(pair_name));
  return SplitMix64(h ^ static_cast<uint64_t>(static_cast<int64_t>(trial)));
}

double UniformUnit(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

Rigid3d SampleDistortion(double max_rotation_deg, double max_translation,
                         std::mt19937_64& rng) {
  REGNET_CHECK(max_rotation_deg >= 0.0 && max_translation >= 0.0 &&
               std::isfinite(max_translation))
      << "distortion bounds must be >= 0, got " << max_rotation_deg << " deg, "
      << max_translation;
  const double a = max_rotation_deg * M_PI / 180.0;
  Eigen::Vector3d phi;
  for (int i = 0; i < 3; ++i) phi[i] = (2.0 * UniformUnit(rng) - 1.0) * a;
  // Uniform direction on the sphere: z uniform in [-1, 1], azimuth uniform.
  const double z = 2.0 * UniformUnit(rng) - 1.0;
  const double azimuth = 2.0 * M_PI * UniformUnit(rng);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  const Eigen::Vector3d dir(r * std::cos(azimuth), r * std::sin(azimuth), z);
  const double norm = UniformUnit(rng) * max_translation;

  Rigid3d delta;
  const double angle = phi.norm();
  if (angle > 0.0) {
    delta.rotation = Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix();
  }
  delta.translation = norm * dir;
  return delta;
}

double MeanValidDepth(const ImageF& depth) {
  double sum = 0.0;
  size_t n = 0;
  for (float z : depth.vector()) {
    if (std::isfinite(z) && z > 0.0f) {
      sum += z;
      ++n;
    }
  }
  return n == 0 ? 0.0 : sum / n;
}

Rigid3d DistortedPose(const Rigid3d& cam1_from_cam0_gt, double mean_depth,
                      const DistortionOptions& options,
                      const std::string& pair_name, int trial) {
  options.Check();
  REGNET_CHECK(std::isfinite(mean_depth) && mean_depth >= 0.0)
      << "distortion of pair '" << pair_name
      << "': mean depth must be finite and >= 0, got " << mean_depth;
  std::mt19937_64 rng(TrialSeed(options.seed, pair_name, trial));
  const Rigid3d delta =
      SampleDistortion(options.max_rotation_deg,
                       options.max_translation_ratio * mean_depth, rng);
  return delta * cam1_from_cam0_gt;
}

}  // namespace regnet
