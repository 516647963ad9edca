#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/image.h"
#include "core/geometry/image_pair.h"
#include "core/geometry/rigid3.h"
#include "loaders/synth/procedural_texture.h"
#include "loaders/synth/synth_scene.h"

namespace regnet {

// Ranges of the per-view photometric changes that make brightness constancy
// fail the way it does with real cameras (exposure, white balance, offset, lens
// vignetting, response curve, sensor noise). Each view draws its own values.
struct PhotometricOptions {
  // False: views show the scene's radiance exactly (identity response, no
  // noise).
  bool enabled = true;
  // Exposure gain drawn log-uniformly in [1 / (1 + x), 1 + x].
  double max_gain_change = 0.35;
  // Per-channel white-balance gain in [1 - x, 1 + x].
  double max_white_balance = 0.08;
  // Additive offset in [-x, x] (fraction of full scale), shared by the
  // channels.
  double max_bias = 0.06;
  // Radial falloff: colour *= 1 - v r^2 with r = 1 at the image corners and v
  // in [0, x].
  double max_vignetting = 0.4;
  // Response curve colour^gamma with gamma drawn log-uniformly in
  // [1 / (1 + x), 1 + x].
  double max_gamma_change = 0.2;
  // Gaussian sensor noise with a standard deviation in [0, x] (fraction of full
  // scale), independent per pixel and channel.
  double max_noise_sigma = 0.012;

  void Check() const;
};

// The photometric change of one view.
struct PhotometricParams {
  Eigen::Vector3f gain = Eigen::Vector3f::Ones();
  Eigen::Vector3f bias = Eigen::Vector3f::Zero();
  float vignetting = 0.0f;
  float gamma = 1.0f;
  float noise_sigma = 0.0f;
  // Seeds the per-pixel noise (counter-based, so independent of threading).
  uint64_t noise_seed = 0;

  // No change at all: the output is the quantised radiance.
  static PhotometricParams Identity() { return PhotometricParams(); }
  // Draws one view's change (Identity() when options.enabled is false; the
  // random stream advances by the same amount either way).
  static PhotometricParams Sample(const PhotometricOptions& options,
                                  SynthRandom& rng);
};

struct SynthRenderOptions {
  // Re-shade pixels on primitive / face boundaries with 4 rotated-grid
  // sub-pixel rays (colour only; depth stays the exact centre-ray depth).
  // Texture detail is anti-aliased separately by the filtered lookup.
  bool antialias_edges = true;
  // Most taps of the anisotropic texture filter (1 = isotropic trilinear).
  int max_anisotropic_taps = 4;
  // Side of the square tiles used to cull objects per screen region (pixels).
  int tile_size = 16;

  void Check() const;
};

// A CPU ray caster for SynthScene: per pixel the nearest intersection with the
// analytic primitives gives the camera-z depth of the ray through the pixel
// centre (x + 0.5, y + 0.5) and a filtered texture lookup in the primitive's
// own surface parametrisation (anisotropic trilinear mip-mapping driven by the
// ray differentials). Shading is Lambertian under the scene's directional
// light, hence view-independent. Rays are traced in row segments of eight
// pixels of a culling tile (eight AVX2 lanes, or two packets of four) and
// shaded four at a time, one SIMD lane each, in single precision, so depth is
// the analytic intersection to float rounding (about 1e-6 relative).
// Thread-safe: Render may be called from several threads. The scene and bank
// must outlive the renderer; construction builds the textures the scene uses.
class SynthRenderer {
 public:
  SynthRenderer(const SynthScene& scene, const TextureBank& bank,
                const SynthRenderOptions& options = {});

  // Camera-z depth only (no shading), for choosing poses quickly at low
  // resolution.
  ImageF RenderDepth(const PinholeCamera& camera, const Rigid3d& cam_from_world,
                     int width, int height) const;

  // The full view: image (RGB8 after the photometric change), exact depth,
  // camera and pose. `primitive_ids`, when given, receives per pixel 8 *
  // primitive index + face (faces as in SynthPrimitive), 0xFFFF for no hit.
  Frame Render(const PinholeCamera& camera, const Rigid3d& cam_from_world,
               int width, int height, const PhotometricParams& photometric,
               Image<uint16_t>* primitive_ids = nullptr) const;

 private:
  struct View;
  struct Packet;
  struct ShadeBatch;
  View MakeView(const PinholeCamera& camera, const Rigid3d& cam_from_world,
                int width, int height) const;
  // Per-column and per-row ray components of the pixel centres (the column
  // table padded to a whole number of packets).
  void RayTable(const View& view, std::vector<float>* ray_a,
                std::vector<float>* ray_b) const;
  // Nearest hits of four camera rays (a, b, 1), one per lane, among the room
  // and `candidates`.
  void TracePacket(const View& view, const int* candidates, int num_candidates,
                   const float* ray_a, const float* ray_b,
                   Packet* packet) const;
  // Nearest hits of the row segment of up to eight pixels (lanes of them in
  // the image) whose rays are ray_a / ray_b[0 .. 8) among tile `tile`'s
  // objects: lanes 0-3 into packets[0], 4-7 into packets[1] (only when lanes >
  // 4). Eight AVX2 lanes where the CPU has them, else two packets.
  void TraceSegment(const View& view, size_t tile, const float* ray_a,
                    const float* ray_b, int lanes, Packet packets[2]) const;
  // The texture lookups and shading factors of a packet's hits; returns the
  // mask of lanes that hit.
  int ShadePacket(const View& view, const Packet& packet, const float* ray_a,
                  const float* ray_b, Texture::Quad* quad, float factor[4],
                  int material[4]) const;
  // ShadePacket() for the lanes in mask `spheres`, which hit spheres.
  void ShadeSpheres(const View& view, const Packet& packet, int spheres,
                    const float* ray_a, const float* ray_b, Texture::Quad* quad,
                    float factor[4], int material[4]) const;
  // The colours of a packet from its texels (in place).
  void FinishQuad(const int material[4], const float factor[4],
                  Texture::QuadRgb* rgb) const;

  // Per material, what every shaded pixel needs (texture built, angle
  // resolved).
  struct MaterialCache {
    const Texture* texture = nullptr;
    double cos_scale = 1.0;  // cos(angle) * texels_per_unit
    double sin_scale = 0.0;
    double width = 1.0, height = 1.0, inv_width = 1.0, inv_height = 1.0;
  };

  const SynthScene& scene_;
  const TextureBank& bank_;
  SynthRenderOptions options_;
  std::vector<MaterialCache> materials_;
  // UseAvx2() at construction.
  bool use_avx2_ = false;
};

// Applies a photometric change to a linear RGB image in [0, 1] (3 channels) and
// quantises it: gain, bias, vignetting, response curve, noise (in that order).
ImageRgb8 ApplyPhotometric(const ImageF& radiance,
                           const PhotometricParams& params);

}  // namespace regnet
