#pragma once

#include <cstdint>
#include <string>

#include "core/geometry/camera.h"
#include "core/geometry/image_pair.h"
#include "loaders/synth/procedural_texture.h"
#include "loaders/synth/synth_renderer.h"
#include "loaders/synth/synth_scene.h"

namespace regnet {

// Everything `regnet synth` varies; defaults are the command's defaults.
struct SynthOptions {
  // Image size of both views.
  int width = 256;
  int height = 192;
  // Focal length as a fraction of the width (fx = fy); DeMoN's normalised
  // intrinsics have fx = 0.89115971 * W (and fy = 1.18821287 * H, equal at
  // 4:3).
  double focal_fraction = 0.89115971;
  // Camera motion between the views (--motion).
  SynthMotionPreset motion = SynthMotionPreset::Demon();
  // Room, objects and surface appearance.
  SynthSceneOptions scene;
  // Procedural bank size and --textures directory.
  TextureBankOptions textures;
  // Per-view photometric changes (--no-photometric disables them).
  PhotometricOptions photometric;
  // Anti-aliasing and culling of the ray caster.
  SynthRenderOptions render;
  // Pairs whose co-visible fraction of v0 pixels is below this are redrawn.
  double min_covisible = 0.4;
  // Relative depth tolerance of the co-visibility occlusion check.
  double covisible_depth_tolerance = 0.03;
  // Poses are screened on depth rendered at 1 / preview_divisor of the size
  // (exactness is then confirmed at full size).
  int preview_divisor = 4;
  // Scenes drawn per pair before giving up (each tries several pose pairs).
  int max_scene_attempts = 50;

  void Check() const;
  // The pinhole camera of both views.
  PinholeCamera Camera() const;
};

// What it took to make one pair (for logs and tests).
struct SynthPairInfo {
  // Scenes drawn until a pair was accepted.
  int scene_attempts = 0;
  // Pose pairs rendered at preview size and rejected.
  int rejected_poses = 0;
  // Co-visible fraction of the accepted pair at full size.
  double covisible = 0.0;
};

// Fraction of v0's pixels that are co-visible in v1: valid depth, projecting in
// front of v1 inside its image, and passing the occlusion check
// |z_in_v1 - D1(nearest pixel)| <= depth_tolerance * z_in_v1.
double CovisibleFraction(const Frame& v0, const Frame& v1,
                         double depth_tolerance);

// Makes synthetic pairs: pair `index` is a function of (seed, index) only, so
// any subset, order or thread count yields the same pairs. Thread-safe.
class SynthGenerator {
 public:
  SynthGenerator(uint64_t seed, const SynthOptions& options);

  const SynthOptions& options() const { return options_; }
  const TextureBank& bank() const { return bank_; }

  // Pair names sort in index order: "synth_00000042".
  static std::string PairName(int64_t index);

  // Renders pair `index`; throws regnet::Error if no acceptable pair was found
  // within the attempt limits (a preset or scene options that cannot be met).
  ImagePair Generate(int64_t index, SynthPairInfo* info = nullptr) const;

 private:
  uint64_t seed_;
  SynthOptions options_;
  TextureBank bank_;
};

}  // namespace regnet
