#include "loaders/synth/synth_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "core/util/check.h"
#include "loaders/synth/cpu_dispatch.h"
#include "loaders/synth/simd_lanes.h"
#include "loaders/synth/synth_kernels.h"

namespace regnet {

// ---------------------------------------------------------------------------
// Photometric changes

void PhotometricOptions::Check() const {
  REGNET_CHECK(max_gain_change >= 0 && max_white_balance >= 0 &&
               max_white_balance < 1 && max_bias >= 0 && max_vignetting >= 0 &&
               max_vignetting < 1 && max_gamma_change >= 0 &&
               max_noise_sigma >= 0)
      << "photometric ranges must be >= 0 (white balance and vignetting < 1)";
}

PhotometricParams PhotometricParams::Sample(const PhotometricOptions& options,
                                            SynthRandom& rng) {
  options.Check();
  PhotometricParams p;
  const double log_gain = std::log1p(options.max_gain_change);
  const float gain =
      static_cast<float>(std::exp(rng.Uniform(-log_gain, log_gain)));
  for (int c = 0; c < 3; ++c) {
    p.gain[c] =
        gain * static_cast<float>(1.0 + rng.Uniform(-options.max_white_balance,
                                                    options.max_white_balance));
  }
  p.bias = Eigen::Vector3f::Constant(
      static_cast<float>(rng.Uniform(-options.max_bias, options.max_bias)));
  p.vignetting = static_cast<float>(rng.Uniform(0.0, options.max_vignetting));
  const double log_gamma = std::log1p(options.max_gamma_change);
  p.gamma = static_cast<float>(std::exp(rng.Uniform(-log_gamma, log_gamma)));
  p.noise_sigma = static_cast<float>(rng.Uniform(0.0, options.max_noise_sigma));
  p.noise_seed = rng.Next();
  if (!options.enabled) return Identity();
  return p;
}

namespace {

inline uint64_t HashPixel(uint64_t seed, uint64_t index) {
  uint64_t z = seed + index * 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Standard normal quantiles at (i + 0.5) / 4096, rescaled to unit variance:
// a 12-bit uniform index gives an (almost) Gaussian value, so one 64-bit hash
// per pixel serves its three channels.
constexpr int kGaussianBits = 12;
const std::vector<float>& GaussianTable() {
  static const std::vector<float> table = [] {
    const int n = 1 << kGaussianBits;
    std::vector<double> q(n);
    for (int i = 0; i < n / 2; ++i) {
      // Solve Phi(x) = p by bisection (Phi(x) = erfc(-x / sqrt 2) / 2).
      const double p = (i + 0.5) / n;
      double lo = -8.0, hi = 0.0;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
      }
      q[i] = 0.5 * (lo + hi);
      q[n - 1 - i] = -q[i];
    }
    double var = 0.0;
    for (double v : q) var += v * v / n;
    std::vector<float> out(n);
    for (int i = 0; i < n; ++i) {
      out[i] = static_cast<float>(q[i] / std::sqrt(var));
    }
    return out;
  }();
  return table;
}

inline float Clamp01(float v) { return std::clamp(v, 0.0f, 1.0f); }

using simd::F4;
using simd::M4;

}  // namespace

ImageRgb8 ApplyPhotometric(const ImageF& radiance,
                           const PhotometricParams& params) {
  REGNET_CHECK(radiance.channels() == 3)
      << "ApplyPhotometric: expected 3 channels, got " << radiance.channels();
  const int w = radiance.width(), h = radiance.height();
  ImageRgb8 out(w, h, 3);
  const bool identity_response = params.gamma == 1.0f;
  const bool noise = params.noise_sigma > 0.0f;
  // The response curve through a table (pow per pixel is the slowest part).
  constexpr int kLut = 4096;
  std::vector<float> lut;
  if (!identity_response) {
    lut.resize(kLut + 2);
    for (int i = 0; i <= kLut + 1; ++i) {
      lut[i] =
          std::pow(std::min(1.0f, static_cast<float>(i) / kLut), params.gamma);
    }
  }
  const float half_w = 0.5f * w, half_h = 0.5f * h;
  const float inv_r2 =
      1.0f / std::max(half_w * half_w + half_h * half_h, 1e-6f);
  std::vector<float> dx2(w);
  for (int x = 0; x < w; ++x) {
    const float dx = x + 0.5f - half_w;
    dx2[x] = dx * dx;
  }
  const float* in = radiance.data();
  uint8_t* dst = out.data();
  // Each channel gets its own 12 bits of the pixel's hash.
  const float* gaussian = GaussianTable().data();
  constexpr uint64_t kIndexMask = (1u << kGaussianBits) - 1;
  const auto noise_values = [&](size_t index, float g[3]) {
    const uint64_t bits = HashPixel(params.noise_seed, index);
    for (int c = 0; c < 3; ++c) {
      g[c] = gaussian[(bits >> (kGaussianBits * c)) & kIndexMask];
    }
  };
  const auto apply = [&](size_t index, float falloff) {
    float g[3] = {0, 0, 0};
    if (noise) noise_values(index, g);
    for (int c = 0; c < 3; ++c) {
      float v = Clamp01((params.gain[c] * in[3 * index + c] + params.bias[c]) *
                        falloff);
      if (!identity_response) {
        const float f = v * kLut;
        const int i = static_cast<int>(f);
        v = lut[i] + (f - i) * (lut[i + 1] - lut[i]);
      }
      if (noise) v += params.noise_sigma * g[c];
      dst[3 * index + c] = static_cast<uint8_t>(Clamp01(v) * 255.0f + 0.5f);
    }
  };
#if defined(__SSE2__)
  // The lanes (synth_kernels.h) take each row's first 4 * (w / 4) pixels,
  // with AVX2 its first 8 * (w / 8) eight at a time, with per lane the float
  // operations of `apply`, so the bytes are the same; their noise values are
  // drawn here, in a row buffer.
  const int lane_pixels = w / 4 * 4;
  std::vector<float> row_noise(noise ? 3 * static_cast<size_t>(lane_pixels)
                                     : 0);
  synth_internal::PhotometricRow kernel;
  for (int k = 0; k < 24; ++k) {
    kernel.gain[k] = params.gain[k % 3];
    kernel.bias[k] = params.bias[k % 3];
  }
  kernel.vignetting = params.vignetting;
  kernel.inv_r2 = inv_r2;
  kernel.sigma = params.noise_sigma;
  kernel.noise = row_noise.data();
  kernel.lut = identity_response ? nullptr : lut.data();
  kernel.dx2 = dx2.data();
  kernel.width = w;
  kernel.add_noise = noise;
#endif
#if defined(REGNET_HAVE_AVX2_PATHS)
  const bool avx2 = UseAvx2();
#endif
  for (int y = 0; y < h; ++y) {
    const float dy = y + 0.5f - half_h;
    const float dy2 = dy * dy;
    const size_t row = static_cast<size_t>(y) * w;
    int x = 0;
#if defined(__SSE2__)
    if (noise) {
      for (int i = 0; i < lane_pixels; ++i) {
        noise_values(row + i, &row_noise[3 * i]);
      }
    }
    kernel.radiance = in + 3 * row;
    kernel.out = dst + 3 * row;
    kernel.dy2 = dy2;
#if defined(REGNET_HAVE_AVX2_PATHS)
    if (avx2) x = synth_internal::PhotometricRowAvx2(kernel);
#endif
    x = synth_internal::PhotometricRowLanes<F4>(kernel, x);
#endif
    for (; x < w; ++x) {
      apply(row + x, 1.0f - params.vignetting * (dx2[x] + dy2) * inv_r2);
    }
  }
  return out;
}

// ---------------------------------------------------------------------------
// Ray casting

namespace {

// Pixels per row segment traced at once (two packets of four).
constexpr int kSegment = 8;

}  // namespace

void SynthRenderOptions::Check() const {
  REGNET_CHECK(max_anisotropic_taps >= 1 && max_anisotropic_taps <= 16)
      << "anisotropic taps must be in [1, 16], got " << max_anisotropic_taps;
  REGNET_CHECK(tile_size >= 1) << "tile size must be >= 1, got " << tile_size;
}

struct SynthRenderer::View {
  PinholeCamera camera;
  int width = 0;
  int height = 0;
  // Per primitive, what the packet tracer reads (float).
  std::vector<synth_internal::TraceShape> shapes;
  // Per primitive, where its shading constants are.
  struct Local {
    // First entry of this primitive's faces in `faces` (-1 for spheres).
    int first_face = -1;
    // Spheres: entry in `spheres`.
    int sphere = -1;
  };
  // How one sphere is shaded, in float (its rotation and the camera centre in
  // its frame are in `shapes`): the light and the ray steps of one pixel (ddx,
  // ddy) in the sphere's frame, and its material's texture mapping (s, t)
  // = (cos_scale a - sin_scale b, sin_scale a + cos_scale b) + offset of the
  // surface coordinates (a, b) = radius (longitude, colatitude).
  struct Sphere {
    float light[3], ddx[3], ddy[3];
    float radius = 1.0f, inv_radius = 1.0f;
    float cos_scale = 1.0f, sin_scale = 0.0f, offset_s = 0.0f, offset_t = 0.0f;
    float width = 1.0f, inv_width = 1.0f, height = 1.0f, inv_height = 1.0f;
    float ambient = 0.0f, diffuse = 0.0f;
    const Texture* texture = nullptr;
    int material = 0;
  };
  std::vector<Sphere> spheres;
  // How one planar face (room / box face, rectangle) is shaded: with the hit
  // at depth z on the camera ray r = (a, b, 1), the texture coordinates are
  // s = z (S . r) + s0 and t = z (T . r) + t0, and a pixel step dr moves the
  // hit by z (dr - (N . dr) / (N . r) r) in the face's plane, N its normal
  // (all in the camera frame, S and T in texels per scene unit).
  struct Face {
    float s_axis[3], t_axis[3], normal[3];
    float s0 = 0.0f, t0 = 0.0f;
    // S, T and N dotted with the ray steps of one pixel in x and y.
    float s_dx = 0.0f, t_dx = 0.0f, n_dx = 0.0f;
    float s_dy = 0.0f, t_dy = 0.0f, n_dy = 0.0f;
    float width = 1.0f, inv_width = 1.0f, height = 1.0f, inv_height = 1.0f;
    const Texture* texture = nullptr;
    int material = 0;
    // ambient + diffuse * Lambert term (the light is directional, so one value
    // per face and view).
    float shading = 1.0f;
  };
  std::vector<Local> locals;
  std::vector<Face> faces;
  // Objects (primitive indices >= 1) whose projection may touch each tile.
  int tiles_x = 0;
  int tiles_y = 0;
  // Tile k's objects are tile_objects[tile_start[k] .. tile_start[k + 1]), in
  // primitive order.
  std::vector<int> tile_start;
  std::vector<int> tile_objects;

  // Camera-frame direction (a, b, 1) of the ray through continuous pixel
  // (u, v), with z = 1 so that the ray parameter of a hit is its camera-z
  // depth.
  double RayB(double v) const { return (v - camera.cy) / camera.fy; }
  double RayA(double u, double b) const {
    return (u - camera.cx - camera.skew * b) / camera.fx;
  }
  // The objects of tile `tile` and their number.
  const int* Candidates(size_t tile, int* count) const {
    *count = tile_start[tile + 1] - tile_start[tile];
    return tile_objects.data() + tile_start[tile];
  }
  size_t TileOf(int x, int y, int tile_size) const {
    return static_cast<size_t>(y / tile_size) * tiles_x + x / tile_size;
  }
};

// The nearest hits of four rays.
struct SynthRenderer::Packet {
  // Camera-z depth of the hit (the ray parameter).
  alignas(16) float t[4];
  // Hit primitive (-1: none) and face.
  int primitive[4];
  int face[4];
};

// Shaded packets waiting for the texture filter.
struct SynthRenderer::ShadeBatch {
  static constexpr int kCapacity = 16;
  int size = 0;
  Packet packet[kCapacity];
  Texture::Quad quad[kCapacity];
  Texture::QuadRgb rgb[kCapacity];
  float factor[kCapacity][4];
  int material[kCapacity][4];
  int mask[kCapacity];
  // The packet's first pixel and how many of its lanes are in the image.
  int x[kCapacity], y[kCapacity], lanes[kCapacity];
};

SynthRenderer::SynthRenderer(const SynthScene& scene, const TextureBank& bank,
                             const SynthRenderOptions& options)
    : scene_(scene), bank_(bank), options_(options), use_avx2_(UseAvx2()) {
  options_.Check();
  for (const auto& p : scene_.primitives) {
    const int faces =
        (p.shape == SynthShape::kRoom || p.shape == SynthShape::kBox) ? 6 : 1;
    REGNET_CHECK(p.material >= 0 &&
                 p.material + faces <=
                     static_cast<int>(scene_.materials.size()))
        << "synthetic scene: primitive material " << p.material
        << " out of range";
  }
  for (const auto& m : scene_.materials) {
    REGNET_CHECK(m.texture >= 0 && m.texture < bank_.size())
        << "synthetic scene: texture " << m.texture << " not in the bank of "
        << bank_.size();
    MaterialCache c;
    c.texture = &bank_.Get(m.texture);
    c.cos_scale = std::cos(static_cast<double>(m.angle)) * m.texels_per_unit;
    c.sin_scale = std::sin(static_cast<double>(m.angle)) * m.texels_per_unit;
    c.width = c.texture->width();
    c.height = c.texture->height();
    c.inv_width = 1.0 / c.width;
    c.inv_height = 1.0 / c.height;
    materials_.push_back(c);
  }
}

SynthRenderer::View SynthRenderer::MakeView(const PinholeCamera& camera,
                                            const Rigid3d& cam_from_world,
                                            int width, int height) const {
  REGNET_CHECK(width > 0 && height > 0)
      << "render size must be positive, got " << width << "x" << height;
  REGNET_CHECK(camera.fx != 0 && camera.fy != 0)
      << "render: camera focal length is 0";
  View view;
  view.camera = camera;
  view.width = width;
  view.height = height;
  const Eigen::Matrix3d world_from_cam = cam_from_world.rotation.transpose();
  const Eigen::Vector3d center = -world_from_cam * cam_from_world.translation;
  // Ray steps of one pixel in x and y, in the camera frame.
  const Eigen::Vector3d ddx_cam(1.0 / camera.fx, 0.0, 0.0);
  const Eigen::Vector3d ddy_cam(-camera.skew / (camera.fx * camera.fy),
                                1.0 / camera.fy, 0.0);
  for (const auto& p : scene_.primitives) {
    View::Local local;
    const Eigen::Matrix3d local_from_world = p.world_from_local.transpose();
    // Rotation from the camera frame to the primitive's frame, the camera
    // centre, the light and the pixel ray steps in that frame.
    const Eigen::Matrix3d local_from_cam = local_from_world * world_from_cam;
    const Eigen::Vector3d o = local_from_world * (center - p.center);
    const Eigen::Vector3d light = local_from_world * scene_.light_direction;
    synth_internal::TraceShape shape;
    shape.shape = p.shape;
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) {
        shape.m[k][c] = static_cast<float>(local_from_cam(k, c));
      }
      shape.origin[k] = static_cast<float>(o[k]);
      shape.slab_lo[k] = static_cast<float>(-p.half_size[k] - o[k]);
      shape.slab_hi[k] = static_cast<float>(p.half_size[k] - o[k]);
    }
    shape.half_x = static_cast<float>(p.half_size.x());
    shape.half_y = static_cast<float>(p.half_size.y());
    shape.sphere_c = static_cast<float>(o.squaredNorm() - p.radius * p.radius);
    view.shapes.push_back(shape);

    // Per-face shading constants; the normal of a face is a signed local axis
    // k, its surface coordinates (a, b) are local axes k1 and k2.
    const bool boxy =
        p.shape == SynthShape::kRoom || p.shape == SynthShape::kBox;
    if (p.shape != SynthShape::kSphere) {
      local.first_face = static_cast<int>(view.faces.size());
    }
    const int num_faces =
        boxy ? 6 : (p.shape == SynthShape::kPlane ? 1 : 0);  // spheres: none
    for (int face = 0; face < num_faces; ++face) {
      int k = 2, k1 = 0, k2 = 1;
      double normal_sign = 1.0, lambert = 0.0;
      int material = p.material;
      if (boxy) {
        k = face / 2;
        k1 = (k + 1) % 3;
        k2 = (k + 2) % 3;
        const double sign = (face & 1) ? 1.0 : -1.0;
        // Rooms are lit from inside (inward normal), boxes from outside.
        normal_sign = p.shape == SynthShape::kRoom ? -sign : sign;
        lambert = std::max(0.0, normal_sign * light[k]);
        material = p.material + face;
      } else {
        // Two-sided and lit alike from both sides, so shading stays
        // view-independent.
        lambert = std::abs(light[2]);
      }
      const SynthMaterial& m = scene_.materials[material];
      const MaterialCache& mc = materials_[material];
      const Eigen::Matrix3d& r = local_from_cam;
      // s = cs a - sn b + offset, t = sn a + cs b + offset, with a = o[k1] +
      // z (row k1 of r) . ray and b likewise.
      const Eigen::Vector3d s_axis =
          mc.cos_scale * r.row(k1) - mc.sin_scale * r.row(k2);
      const Eigen::Vector3d t_axis =
          mc.sin_scale * r.row(k1) + mc.cos_scale * r.row(k2);
      const Eigen::Vector3d normal = normal_sign * r.row(k);
      double s0 = mc.cos_scale * o[k1] - mc.sin_scale * o[k2] + m.offset.x();
      double t0 = mc.sin_scale * o[k1] + mc.cos_scale * o[k2] + m.offset.y();
      // The texture repeats: one period keeps the float sums small.
      s0 -= std::floor(s0 * mc.inv_width) * mc.width;
      t0 -= std::floor(t0 * mc.inv_height) * mc.height;
      View::Face f;
      for (int c = 0; c < 3; ++c) {
        f.s_axis[c] = static_cast<float>(s_axis[c]);
        f.t_axis[c] = static_cast<float>(t_axis[c]);
        f.normal[c] = static_cast<float>(normal[c]);
      }
      f.s0 = static_cast<float>(s0);
      f.t0 = static_cast<float>(t0);
      f.s_dx = static_cast<float>(s_axis.dot(ddx_cam));
      f.t_dx = static_cast<float>(t_axis.dot(ddx_cam));
      f.n_dx = static_cast<float>(normal.dot(ddx_cam));
      f.s_dy = static_cast<float>(s_axis.dot(ddy_cam));
      f.t_dy = static_cast<float>(t_axis.dot(ddy_cam));
      f.n_dy = static_cast<float>(normal.dot(ddy_cam));
      f.width = static_cast<float>(mc.width);
      f.inv_width = static_cast<float>(mc.inv_width);
      f.height = static_cast<float>(mc.height);
      f.inv_height = static_cast<float>(mc.inv_height);
      f.texture = mc.texture;
      f.material = material;
      f.shading = static_cast<float>(scene_.ambient + scene_.diffuse * lambert);
      view.faces.push_back(f);
    }
    if (p.shape == SynthShape::kSphere) {
      View::Sphere sphere;
      const Eigen::Vector3d ddx = local_from_cam * ddx_cam;
      const Eigen::Vector3d ddy = local_from_cam * ddy_cam;
      for (int k = 0; k < 3; ++k) {
        sphere.light[k] = static_cast<float>(light[k]);
        sphere.ddx[k] = static_cast<float>(ddx[k]);
        sphere.ddy[k] = static_cast<float>(ddy[k]);
      }
      const SynthMaterial& m = scene_.materials[p.material];
      const MaterialCache& mc = materials_[p.material];
      sphere.radius = static_cast<float>(p.radius);
      sphere.inv_radius = static_cast<float>(1.0 / p.radius);
      sphere.cos_scale = static_cast<float>(mc.cos_scale);
      sphere.sin_scale = static_cast<float>(mc.sin_scale);
      sphere.offset_s = m.offset.x();
      sphere.offset_t = m.offset.y();
      sphere.width = static_cast<float>(mc.width);
      sphere.inv_width = static_cast<float>(mc.inv_width);
      sphere.height = static_cast<float>(mc.height);
      sphere.inv_height = static_cast<float>(mc.inv_height);
      sphere.ambient = static_cast<float>(scene_.ambient);
      sphere.diffuse = static_cast<float>(scene_.diffuse);
      sphere.texture = mc.texture;
      sphere.material = p.material;
      local.sphere = static_cast<int>(view.spheres.size());
      view.spheres.push_back(sphere);
    }
    view.locals.push_back(local);
  }

  // Tile culling: the projection of a convex set in front of the camera lies in
  // the convex hull of its projected corners, so their bounding box is
  // conservative. An object reaching behind the near plane goes to every tile.
  const int ts = options_.tile_size;
  view.tiles_x = (width + ts - 1) / ts;
  view.tiles_y = (height + ts - 1) / ts;
  const size_t num_tiles = static_cast<size_t>(view.tiles_x) * view.tiles_y;
  // Per object its tile rectangle [tx0, tx1] x [ty0, ty1] (empty if unseen).
  struct TileRange {
    int primitive, tx0, tx1, ty0, ty1;
  };
  std::vector<TileRange> ranges;
  std::vector<Eigen::Vector3d> corners;
  for (int i = 1; i < static_cast<int>(scene_.primitives.size()); ++i) {
    const SynthPrimitive& p = scene_.primitives[i];
    corners.clear();
    if (p.shape == SynthShape::kSphere) {
      for (int k = 0; k < 8; ++k) {
        corners.push_back(p.center +
                          p.radius * Eigen::Vector3d(k & 1 ? 1 : -1,
                                                     k & 2 ? 1 : -1,
                                                     k & 4 ? 1 : -1));
      }
    } else {
      const Eigen::Vector3d h = p.half_size;
      const int n = p.shape == SynthShape::kPlane ? 4 : 8;
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3d local(k & 1 ? h.x() : -h.x(),
                                    k & 2 ? h.y() : -h.y(),
                                    p.shape == SynthShape::kPlane ? 0.0
                                    : (k & 4)                     ? h.z()
                                                                  : -h.z());
        corners.push_back(p.center + p.world_from_local * local);
      }
    }
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    bool behind = false;
    for (const auto& c : corners) {
      const Eigen::Vector3d x = cam_from_world * c;
      if (x.z() < 1e-3) {
        behind = true;
        break;
      }
      const Eigen::Vector2d uv = camera.Project(x);
      umin = std::min(umin, uv.x());
      umax = std::max(umax, uv.x());
      vmin = std::min(vmin, uv.y());
      vmax = std::max(vmax, uv.y());
    }
    int tx0 = 0, tx1 = view.tiles_x - 1, ty0 = 0, ty1 = view.tiles_y - 1;
    if (!behind) {
      if (umax < -1 || vmax < -1 || umin > width + 1 || vmin > height + 1)
        continue;
      tx0 = std::max(tx0, static_cast<int>(std::floor((umin - 1) / ts)));
      tx1 = std::min(tx1, static_cast<int>(std::floor((umax + 1) / ts)));
      ty0 = std::max(ty0, static_cast<int>(std::floor((vmin - 1) / ts)));
      ty1 = std::min(ty1, static_cast<int>(std::floor((vmax + 1) / ts)));
    }
    ranges.push_back({i, tx0, tx1, ty0, ty1});
  }
  // Counting sort of (tile, object) by tile, objects in primitive order.
  const auto for_each_tile = [&](const TileRange& r, auto visit) {
    for (int ty = r.ty0; ty <= r.ty1; ++ty) {
      for (int tx = r.tx0; tx <= r.tx1; ++tx) {
        visit(static_cast<size_t>(ty) * view.tiles_x + tx);
      }
    }
  };
  std::vector<int> fill(num_tiles, 0);
  for (const TileRange& r : ranges) {
    for_each_tile(r, [&](size_t k) { ++fill[k]; });
  }
  view.tile_start.assign(num_tiles + 1, 0);
  for (size_t k = 0; k < num_tiles; ++k) {
    view.tile_start[k + 1] = view.tile_start[k] + fill[k];
    fill[k] = view.tile_start[k];
  }
  view.tile_objects.resize(view.tile_start[num_tiles]);
  for (const TileRange& r : ranges) {
    for_each_tile(
        r, [&](size_t k) { view.tile_objects[fill[k]++] = r.primitive; });
  }
  return view;
}

void SynthRenderer::TracePacket(const View& view, const int* candidates,
                                int num_candidates, const float* ray_a,
                                const float* ray_b, Packet* packet) const {
  synth_internal::TraceLanes<F4>(view.shapes.data(), candidates, num_candidates,
                                 ray_a, ray_b, packet->t, packet->primitive,
                                 packet->face);
}

void SynthRenderer::TraceSegment(const View& view, size_t tile,
                                 const float* ray_a, const float* ray_b,
                                 int lanes, Packet packets[2]) const {
  int count;
  const int* candidates = view.Candidates(tile, &count);
#if defined(REGNET_HAVE_AVX2_PATHS)
  if (use_avx2_ && lanes > 4) {
    alignas(32) float t[8];
    int primitive[8], face[8] = {};
    synth_internal::TraceLanes8Avx2(view.shapes.data(), candidates, count,
                                    ray_a, ray_b, t, primitive, face);
    for (int j = 0; j < 8; ++j) {
      packets[j / 4].t[j % 4] = t[j];
      packets[j / 4].primitive[j % 4] = primitive[j];
      packets[j / 4].face[j % 4] = face[j];
    }
    return;
  }
#endif
  TracePacket(view, candidates, count, ray_a, ray_b, &packets[0]);
  if (lanes > 4) {
    TracePacket(view, candidates, count, ray_a + 4, ray_b + 4, &packets[1]);
  }
}

int SynthRenderer::ShadePacket(const View& view, const Packet& packet,
                               const float* ray_a, const float* ray_b,
                               Texture::Quad* quad, float factor[4],
                               int material[4]) const {
  // Faces in lanes, spheres one lane at a time; then lanes without a hit
  // repeat a hit lane's lookup, so every lane's texture is valid.
  int mask = 0, spheres = 0;
  const View::Face* face[4] = {nullptr, nullptr, nullptr, nullptr};
  for (int j = 0; j < 4; ++j) {
    const int primitive = packet.primitive[j];
    if (primitive < 0) continue;
    mask |= 1 << j;
    const View::Local& l = view.locals[primitive];
    if (l.first_face < 0) {
      spheres |= 1 << j;
    } else {
      face[j] = &view.faces[l.first_face + packet.face[j]];
    }
  }
  if (!mask) return 0;
  if (spheres != mask) {
    // The lane gathers need a face in every lane: take any face hit.
    int src = 0;
    while (!face[src]) ++src;
    for (int j = 0; j < 4; ++j) {
      if (!face[j]) face[j] = face[src];
    }
    // Most packets lie on one face: its values then go to every lane at once.
    const bool one_face =
        face[0] == face[1] && face[0] == face[2] && face[0] == face[3];
    const auto lanes = [&](float View::Face::*field) {
      if (one_face) return F4::Set1(face[0]->*field);
      alignas(16) float v[4];
      for (int j = 0; j < 4; ++j) v[j] = face[j]->*field;
      return F4::Load(v);
    };
    const auto axis = [&](float(View::Face::*field)[3], int c) {
      if (one_face) return F4::Set1((face[0]->*field)[c]);
      alignas(16) float v[4];
      for (int j = 0; j < 4; ++j) v[j] = (face[j]->*field)[c];
      return F4::Load(v);
    };
    const F4 a = F4::Load(ray_a), b = F4::Load(ray_b), z = F4::Load(packet.t);
    const F4 sr = axis(&View::Face::s_axis, 0) * a +
                  axis(&View::Face::s_axis, 1) * b +
                  axis(&View::Face::s_axis, 2);
    const F4 tr = axis(&View::Face::t_axis, 0) * a +
                  axis(&View::Face::t_axis, 1) * b +
                  axis(&View::Face::t_axis, 2);
    F4 nr = axis(&View::Face::normal, 0) * a +
            axis(&View::Face::normal, 1) * b + axis(&View::Face::normal, 2);
    // Grazing rays: bound the footprint's growth.
    nr = Select(Abs(nr) > F4::Set1(1e-6f), nr,
                Select(nr < F4::Set1(0.0f), F4::Set1(-1e-6f), F4::Set1(1e-6f)));
    const F4 inv_nr = F4::Set1(1.0f) / nr;
    const F4 s = z * sr + lanes(&View::Face::s0);
    const F4 t = z * tr + lanes(&View::Face::t0);
    Store(quad->s, s - Floor(s * lanes(&View::Face::inv_width)) *
                           lanes(&View::Face::width));
    Store(quad->t, t - Floor(t * lanes(&View::Face::inv_height)) *
                           lanes(&View::Face::height));
    const F4 qx = lanes(&View::Face::n_dx) * inv_nr;
    const F4 qy = lanes(&View::Face::n_dy) * inv_nr;
    Store(quad->dsdx, z * (lanes(&View::Face::s_dx) - qx * sr));
    Store(quad->dtdx, z * (lanes(&View::Face::t_dx) - qx * tr));
    Store(quad->dsdy, z * (lanes(&View::Face::s_dy) - qy * sr));
    Store(quad->dtdy, z * (lanes(&View::Face::t_dy) - qy * tr));
    for (int j = 0; j < 4; ++j) {
      quad->texture[j] = face[j]->texture;
      factor[j] = face[j]->shading;
      material[j] = face[j]->material;
    }
  }
  if (spheres) {
    ShadeSpheres(view, packet, spheres, ray_a, ray_b, quad, factor, material);
  }
  if (mask != 0xF) {
    int src = 0;
    while (!(mask >> src & 1)) ++src;
    for (int j = 0; j < 4; ++j) {
      if (mask >> j & 1) continue;
      quad->texture[j] = quad->texture[src];
      quad->s[j] = quad->s[src];
      quad->t[j] = quad->t[src];
      quad->dsdx[j] = quad->dsdx[src];
      quad->dtdx[j] = quad->dtdx[src];
      quad->dsdy[j] = quad->dsdy[src];
      quad->dtdy[j] = quad->dtdy[src];
      factor[j] = factor[src];
      material[j] = material[src];
    }
  }
  return mask;
}

namespace {

// atan2(y, x) in lanes to a few float ulps: the octant reduction to [0, 1],
// then atan(t) = pi/4 + atan((t - 1) / (t + 1)) above tan(pi/8) and Cephes'
// atanf polynomial on [0, tan(pi/8)].
F4 Atan2(F4 y, F4 x) {
  const F4 zero = F4::Set1(0.0f);
  const F4 ax = Abs(x), ay = Abs(y);
  const F4 big = Max(ax, ay), small = Min(ax, ay);
  F4 t = Select(big > zero, small / big, zero);
  const M4 upper = t > F4::Set1(0.41421356f);
  const F4 base = Select(upper, F4::Set1(0.78539816f), zero);
  t = Select(upper, (t - F4::Set1(1.0f)) / (t + F4::Set1(1.0f)), t);
  const F4 z = t * t;
  const F4 p =
      (((F4::Set1(8.05374449538e-2f) * z - F4::Set1(1.38776856032e-1f)) * z +
        F4::Set1(1.99777106478e-1f)) *
           z -
       F4::Set1(3.33329491539e-1f)) *
      z;
  F4 r = base + (t + p * t);
  r = Select(ay > ax, F4::Set1(1.57079633f) - r, r);
  r = Select(x < zero, F4::Set1(3.14159265f) - r, r);
  return Select(y < zero, zero - r, r);
}

}  // namespace

void SynthRenderer::ShadeSpheres(const View& view, const Packet& packet,
                                 int spheres, const float* ray_a,
                                 const float* ray_b, Texture::Quad* quad,
                                 float factor[4], int material[4]) const {
  // Lanes on no sphere compute with a sphere lane's values (discarded).
  const View::Sphere* sphere[4] = {nullptr, nullptr, nullptr, nullptr};
  const synth_internal::TraceShape* shape[4] = {nullptr, nullptr, nullptr,
                                                nullptr};
  int src = -1;
  for (int j = 0; j < 4; ++j) {
    if (!(spheres >> j & 1)) continue;
    sphere[j] = &view.spheres[view.locals[packet.primitive[j]].sphere];
    shape[j] = &view.shapes[packet.primitive[j]];
    if (src < 0) src = j;
  }
  for (int j = 0; j < 4; ++j) {
    if (!sphere[j]) {
      sphere[j] = sphere[src];
      shape[j] = shape[src];
    }
  }
  const bool one_sphere = sphere[0] == sphere[1] && sphere[0] == sphere[2] &&
                          sphere[0] == sphere[3];
  const auto lanes = [&](float View::Sphere::*field) {
    if (one_sphere) return F4::Set1(sphere[0]->*field);
    alignas(16) float v[4];
    for (int j = 0; j < 4; ++j) v[j] = sphere[j]->*field;
    return F4::Load(v);
  };
  const auto vec = [&](float(View::Sphere::*field)[3], F4 out[3]) {
    for (int c = 0; c < 3; ++c) {
      alignas(16) float v[4];
      for (int j = 0; j < 4; ++j) v[j] = (sphere[j]->*field)[c];
      out[c] = one_sphere ? F4::Set1(v[0]) : F4::Load(v);
    }
  };
  const F4 zero = F4::Set1(0.0f);
  const F4 a = F4::Load(ray_a), b = F4::Load(ray_b), z = F4::Load(packet.t);
  // The ray direction, hit point and normal in the sphere's frame.
  F4 d[3], x[3], n[3];
  const F4 radius = lanes(&View::Sphere::radius);
  const F4 inv_radius = lanes(&View::Sphere::inv_radius);
  for (int k = 0; k < 3; ++k) {
    alignas(16) float m0[4], m1[4], m2[4], origin[4];
    for (int j = 0; j < 4; ++j) {
      m0[j] = shape[j]->m[k][0];
      m1[j] = shape[j]->m[k][1];
      m2[j] = shape[j]->m[k][2];
      origin[j] = shape[j]->origin[k];
    }
    d[k] = F4::Load(m0) * a + (F4::Load(m1) * b + F4::Load(m2));
    x[k] = F4::Load(origin) + z * d[k];
    n[k] = x[k] * inv_radius;
  }
  // Surface coordinates: longitude and colatitude arc lengths, and their
  // gradients on the surface.
  const F4 rho = Max(Sqrt(x[0] * x[0] + x[1] * x[1]), F4::Set1(1e-9f) * radius);
  const F4 along = radius * Atan2(x[1], x[0]);
  const F4 across = radius * Atan2(rho, x[2]);
  const F4 ga = radius / (rho * rho);
  const F4 gb = x[2] / (radius * rho);
  const F4 grad_a[3] = {zero - x[1] * ga, x[0] * ga, zero};
  const F4 grad_b[3] = {x[0] * gb, x[1] * gb, zero - rho * inv_radius};
  const F4 cs = lanes(&View::Sphere::cos_scale);
  const F4 sn = lanes(&View::Sphere::sin_scale);
  const F4 s = cs * along - sn * across + lanes(&View::Sphere::offset_s);
  const F4 t = sn * along + cs * across + lanes(&View::Sphere::offset_t);
  F4 grad_s[3], grad_t[3];
  for (int k = 0; k < 3; ++k) {
    grad_s[k] = cs * grad_a[k] - sn * grad_b[k];
    grad_t[k] = sn * grad_a[k] + cs * grad_b[k];
  }
  const auto dot = [](const F4 u[3], const F4 v[3]) {
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
  };
  F4 light[3], ddx[3], ddy[3];
  vec(&View::Sphere::light, light);
  vec(&View::Sphere::ddx, ddx);
  vec(&View::Sphere::ddy, ddy);
  // Ray differentials: the hit point moves in the tangent plane by
  // dX = z (dd - (n . dd) / (n . d) d) for a direction change dd.
  F4 nd = dot(n, d);
  nd = Select(Abs(nd) > F4::Set1(1e-6f), nd,
              Select(nd < zero, F4::Set1(-1e-6f), F4::Set1(1e-6f)));
  const F4 qx = dot(n, ddx) / nd, qy = dot(n, ddy) / nd;
  F4 dxdp[3], dydp[3];
  for (int k = 0; k < 3; ++k) {
    dxdp[k] = z * (ddx[k] - qx * d[k]);
    dydp[k] = z * (ddy[k] - qy * d[k]);
  }
  const F4 shading = lanes(&View::Sphere::ambient) +
                     lanes(&View::Sphere::diffuse) * Max(dot(n, light), zero);
  alignas(16) float out[7][4];
  // Wrapped into one period so that float texture coordinates stay exact.
  Store(out[0], s - Floor(s * lanes(&View::Sphere::inv_width)) *
                        lanes(&View::Sphere::width));
  Store(out[1], t - Floor(t * lanes(&View::Sphere::inv_height)) *
                        lanes(&View::Sphere::height));
  Store(out[2], dot(grad_s, dxdp));
  Store(out[3], dot(grad_t, dxdp));
  Store(out[4], dot(grad_s, dydp));
  Store(out[5], dot(grad_t, dydp));
  Store(out[6], shading);
  for (int j = 0; j < 4; ++j) {
    if (!(spheres >> j & 1)) continue;
    quad->texture[j] = sphere[j]->texture;
    quad->s[j] = out[0][j];
    quad->t[j] = out[1][j];
    quad->dsdx[j] = out[2][j];
    quad->dtdx[j] = out[3][j];
    quad->dsdy[j] = out[4][j];
    quad->dtdy[j] = out[5][j];
    factor[j] = out[6][j];
    material[j] = sphere[j]->material;
  }
}

void SynthRenderer::FinishQuad(const int material[4], const float factor[4],
                               Texture::QuadRgb* rgb) const {
  // colour = max(0, (color_matrix * texel + color_offset) * factor), the
  // matrix product in Eigen's order; four lanes at once when they share the
  // material (the same arithmetic either way).
  if (material[0] == material[1] && material[0] == material[2] &&
      material[0] == material[3]) {
    const SynthMaterial& m = scene_.materials[material[0]];
    const Eigen::Matrix3f& c = m.color_matrix;
    const F4 r = F4::Load(rgb->r), g = F4::Load(rgb->g), b = F4::Load(rgb->b);
    const F4 f = F4::Load(factor);
    float* out[3] = {rgb->r, rgb->g, rgb->b};
    for (int i = 0; i < 3; ++i) {
      const F4 v = (F4::Set1(c(i, 0)) * r +
                    (F4::Set1(c(i, 1)) * g + F4::Set1(c(i, 2)) * b) +
                    F4::Set1(m.color_offset[i])) *
                   f;
      Store(out[i], Select(v < F4::Set1(0.0f), F4::Set1(0.0f), v));
    }
    return;
  }
  for (int j = 0; j < 4; ++j) {
    const SynthMaterial& m = scene_.materials[material[j]];
    const Eigen::Matrix3f& c = m.color_matrix;
    const float r = rgb->r[j], g = rgb->g[j], b = rgb->b[j];
    float* out[3] = {&rgb->r[j], &rgb->g[j], &rgb->b[j]};
    for (int i = 0; i < 3; ++i) {
      const float v =
          (c(i, 0) * r + (c(i, 1) * g + c(i, 2) * b) + m.color_offset[i]) *
          factor[j];
      *out[i] = v < 0.0f ? 0.0f : v;
    }
  }
}

void SynthRenderer::RayTable(const View& view, std::vector<float>* ray_a,
                             std::vector<float>* ray_b) const {
  // Pixel-centre rays (x + 0.5, y + 0.5): b depends on the row only and, for
  // a camera without skew, a on the column only. Columns run on past the
  // width to fill the last packet.
  ray_b->resize(view.height);
  ray_a->resize(view.width + kSegment);
  for (int y = 0; y < view.height; ++y) {
    (*ray_b)[y] = static_cast<float>(view.RayB(y + 0.5));
  }
  for (int x = 0; x < view.width + kSegment; ++x) {
    (*ray_a)[x] = static_cast<float>(view.RayA(x + 0.5, 0.0));
  }
}

namespace {

// Calls visit(tile, x0, y, lanes, a, b) for every segment of up to
// kSegment pixels of the view's tile grid: the row segment of tile `tile`
// starting at (x0, y), `lanes` of its pixels inside the image, with the rays'
// a and b components (kSegment of each).
template <typename View, typename Visit>
void ForEachSegment(const View& view, int tile_size,
                    const std::vector<float>& ray_a,
                    const std::vector<float>& ray_b, Visit visit) {
  alignas(32) float a[kSegment], b[kSegment];
  for (int ty = 0; ty < view.tiles_y; ++ty) {
    for (int tx = 0; tx < view.tiles_x; ++tx) {
      const int x_end = std::min(view.width, (tx + 1) * tile_size);
      const int y_end = std::min(view.height, (ty + 1) * tile_size);
      for (int y = ty * tile_size; y < y_end; ++y) {
        for (int j = 0; j < kSegment; ++j) b[j] = ray_b[y];
        for (int x0 = tx * tile_size; x0 < x_end; x0 += kSegment) {
          for (int j = 0; j < kSegment; ++j) {
            a[j] = view.camera.skew == 0.0
                       ? ray_a[x0 + j]
                       : static_cast<float>(view.RayA(x0 + j + 0.5, b[j]));
          }
          visit(static_cast<size_t>(ty) * view.tiles_x + tx, x0, y,
                std::min(kSegment, x_end - x0), a, b);
        }
      }
    }
  }
}

#if defined(__SSE2__)
// Writes the packet's four colours as 12 interleaved floats r g b r g b ...
inline void InterleaveRgb(const Texture::QuadRgb& rgb, float* out) {
  const __m128 r = _mm_load_ps(rgb.r), g = _mm_load_ps(rgb.g),
               b = _mm_load_ps(rgb.b);
  const __m128 rg01 = _mm_unpacklo_ps(r, g);  // r0 g0 r1 g1
  const __m128 rg23 = _mm_unpackhi_ps(r, g);  // r2 g2 r3 g3
  const __m128 b0r1 =
      _mm_shuffle_ps(b, r, _MM_SHUFFLE(1, 1, 0, 0));  // b0 b0 r1 r1
  const __m128 g1b1 =
      _mm_shuffle_ps(g, b, _MM_SHUFFLE(1, 1, 1, 1));  // g1 g1 b1 b1
  const __m128 b2r3 =
      _mm_shuffle_ps(b, r, _MM_SHUFFLE(3, 3, 2, 2));  // b2 b2 r3 r3
  const __m128 g3b3 =
      _mm_shuffle_ps(g, b, _MM_SHUFFLE(3, 3, 3, 3));  // g3 g3 b3 b3
  _mm_storeu_ps(out, _mm_shuffle_ps(rg01, b0r1, _MM_SHUFFLE(2, 0, 1, 0)));
  _mm_storeu_ps(out + 4, _mm_shuffle_ps(g1b1, rg23, _MM_SHUFFLE(1, 0, 2, 0)));
  _mm_storeu_ps(out + 8, _mm_shuffle_ps(b2r3, g3b3, _MM_SHUFFLE(2, 0, 2, 0)));
}
#endif

// Render()'s per-view buffers, reused by each thread.
struct RenderScratch {
  ImageF radiance;
  Image<uint16_t> ids;
  std::vector<float> ray_a, ray_b;
  // Edge flags (8 zero bytes past the last pixel) and edge pixel indices.
  std::vector<uint8_t> edge;
  std::vector<int> edge_pixels;

  // Black radiance and no primitive ids for a width x height view.
  void Reset(int width, int height) {
    if (radiance.width() != width || radiance.height() != height) {
      radiance = ImageF(width, height, 3, 0.0f);
      ids = Image<uint16_t>(width, height, 1, 0xFFFF);
      const size_t pixels = static_cast<size_t>(width) * height;
      edge.assign(pixels + 8, 0);
      edge_pixels.resize(pixels + 8);
      return;
    }
    std::fill(radiance.vector().begin(), radiance.vector().end(), 0.0f);
    std::fill(ids.vector().begin(), ids.vector().end(), uint16_t{0xFFFF});
  }
};

}  // namespace

ImageF SynthRenderer::RenderDepth(const PinholeCamera& camera,
                                  const Rigid3d& cam_from_world, int width,
                                  int height) const {
  const View view = MakeView(camera, cam_from_world, width, height);
  std::vector<float> ray_a, ray_b;
  RayTable(view, &ray_a, &ray_b);
  ImageF depth(width, height, 1, 0.0f);
  Packet segment[2];
  ForEachSegment(view, options_.tile_size, ray_a, ray_b,
                 [&](size_t tile, int x0, int y, int lanes, const float* a,
                     const float* b) {
                   TraceSegment(view, tile, a, b, lanes, segment);
                   for (int j = 0; j < lanes; ++j) {
                     const Packet& packet = segment[j / 4];
                     if (packet.primitive[j % 4] >= 0) {
                       depth.at(x0 + j, y) = packet.t[j % 4];
                     }
                   }
                 });
  return depth;
}

Frame SynthRenderer::Render(const PinholeCamera& camera,
                            const Rigid3d& cam_from_world, int width,
                            int height, const PhotometricParams& photometric,
                            Image<uint16_t>* primitive_ids) const {
  const View view = MakeView(camera, cam_from_world, width, height);
  // The scratch images stay with the thread from view to view: allocated
  // afresh, their megabyte or so would mostly land on pages never touched
  // before (page faults), as the heap creeps up between the pairs waiting
  // to be written.
  thread_local RenderScratch scratch;
  scratch.Reset(width, height);
  ImageF& radiance = scratch.radiance;
  Image<uint16_t>& ids = scratch.ids;
  ImageF depth(width, height, 1, 0.0f);
  const int ts = options_.tile_size;
  const int taps = options_.max_anisotropic_taps;
  std::vector<float>& ray_a = scratch.ray_a;
  std::vector<float>& ray_b = scratch.ray_b;
  RayTable(view, &ray_a, &ray_b);
  // Shaded packets wait in a batch so that the texture filter can take them
  // several at a time (Texture::SampleQuads); each pixel is written once, so
  // the order does not matter.
  ShadeBatch batch;
  const auto write_centre_rays = [&]() {
    Texture::SampleQuads(batch.quad, batch.size, taps, batch.rgb);
    for (int i = 0; i < batch.size; ++i) {
      Texture::QuadRgb& rgb = batch.rgb[i];
      const Packet& packet = batch.packet[i];
      FinishQuad(batch.material[i], batch.factor[i], &rgb);
      float* depth_out = &depth.at(batch.x[i], batch.y[i]);
      uint16_t* id_out = &ids.at(batch.x[i], batch.y[i]);
      float* out = &radiance.at(batch.x[i], batch.y[i], 0);
#if defined(__SSE2__)
      if (batch.mask[i] == 0xF && batch.lanes[i] == 4) {  // four hits
        _mm_storeu_ps(depth_out, _mm_load_ps(packet.t));
        // 8 primitive + face to 16 bits (the offset keeps packs' signed
        // saturation away).
        const __m128i id = _mm_sub_epi32(
            _mm_add_epi32(
                _mm_slli_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(
                                   packet.primitive)),
                               3),
                _mm_loadu_si128(reinterpret_cast<const __m128i*>(packet.face))),
            _mm_set1_epi32(32768));
        _mm_storel_epi64(
            reinterpret_cast<__m128i*>(id_out),
            _mm_xor_si128(_mm_packs_epi32(id, id), _mm_set1_epi16(-32768)));
        InterleaveRgb(rgb, out);
        continue;
      }
#endif
      for (int j = 0; j < batch.lanes[i]; ++j) {
        if (!(batch.mask[i] >> j & 1)) continue;
        depth_out[j] = packet.t[j];
        id_out[j] =
            static_cast<uint16_t>(8 * packet.primitive[j] + packet.face[j]);
        out[3 * j] = rgb.r[j];
        out[3 * j + 1] = rgb.g[j];
        out[3 * j + 2] = rgb.b[j];
      }
    }
    batch.size = 0;
  };
  Packet segment[2];
  ForEachSegment(view, ts, ray_a, ray_b,
                 [&](size_t tile, int x0, int y, int lanes, const float* a,
                     const float* b) {
                   if (batch.size + 2 > ShadeBatch::kCapacity)
                     write_centre_rays();
                   TraceSegment(view, tile, a, b, lanes, segment);
                   for (int h = 0; 4 * h < lanes; ++h) {
                     const int i = batch.size;
                     batch.packet[i] = segment[h];
                     batch.mask[i] = ShadePacket(
                         view, segment[h], a + 4 * h, b + 4 * h, &batch.quad[i],
                         batch.factor[i], batch.material[i]);
                     if (!batch.mask[i]) continue;
                     batch.x[i] = x0 + 4 * h;
                     batch.y[i] = y;
                     batch.lanes[i] = std::min(4, lanes - 4 * h);
                     ++batch.size;
                   }
                 });
  write_centre_rays();

  if (options_.antialias_edges) {
    // Pixels on a primitive or face boundary get the mean of 4 rotated-grid
    // sub-pixel samples, traced as one packet; the centre-ray depth is kept.
    // A pixel is an edge pixel when its id differs from a 4-neighbour's;
    // their indices in row-major order (whole-row compares, which the compiler
    // vectorises, then a branch-free compaction of the words holding flags).
    std::vector<uint8_t>& edge = scratch.edge;
    const uint16_t* id = ids.data();
    for (int y = 0; y < height; ++y) {
      const uint16_t* row = id + static_cast<size_t>(y) * width;
      const uint16_t* above = y > 0 ? row - width : row;
      const uint16_t* below = y + 1 < height ? row + width : row;
      uint8_t* e = edge.data() + static_cast<size_t>(y) * width;
      for (int x = 0; x < width; ++x) {
        e[x] = (row[x] != above[x]) | (row[x] != below[x]);
      }
      for (int x = 0; x + 1 < width; ++x) e[x] |= row[x] != row[x + 1];
      for (int x = 1; x < width; ++x) e[x] |= row[x] != row[x - 1];
    }
    // Eight flags at a time: most words hold none.
    std::vector<int>& edge_pixels = scratch.edge_pixels;
    size_t num_edge_pixels = 0;
    const size_t num_pixels = static_cast<size_t>(width) * height;
    for (size_t k = 0; k < num_pixels; k += 8) {
      uint64_t word;
      std::memcpy(&word, edge.data() + k, sizeof(word));
      if (word == 0) continue;
      for (size_t j = k; j < k + 8; ++j) {
        edge_pixels[num_edge_pixels] = static_cast<int>(j);
        num_edge_pixels += edge[j];
      }
    }
    static const double kOffsets[4][2] = {
        {-0.125, -0.375}, {0.375, -0.125}, {0.125, 0.375}, {-0.375, 0.125}};
    const auto write_edge_pixels = [&]() {
      Texture::SampleQuads(batch.quad, batch.size, taps, batch.rgb);
      for (int i = 0; i < batch.size; ++i) {
        Texture::QuadRgb& rgb = batch.rgb[i];
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        if (batch.mask[i]) {
          FinishQuad(batch.material[i], batch.factor[i], &rgb);
          for (int j = 0; j < 4; ++j) {
            if (batch.mask[i] >> j & 1) {
              sum += Eigen::Vector3f(rgb.r[j], rgb.g[j], rgb.b[j]);
            }
          }
        }
        float* out = &radiance.at(batch.x[i], batch.y[i], 0);
        for (int k = 0; k < 3; ++k) out[k] = 0.25f * sum[k];
      }
      batch.size = 0;
    };
    alignas(16) float a[4], b[4];
    for (size_t e = 0; e < num_edge_pixels; ++e) {
      const int x = edge_pixels[e] % width, y = edge_pixels[e] / width;
      for (int j = 0; j < 4; ++j) {
        const double rb = view.RayB(y + 0.5 + kOffsets[j][1]);
        b[j] = static_cast<float>(rb);
        a[j] = static_cast<float>(view.RayA(x + 0.5 + kOffsets[j][0], rb));
      }
      int count;
      const int* candidates = view.Candidates(view.TileOf(x, y, ts), &count);
      const int i = batch.size;
      Packet& packet = batch.packet[i];
      TracePacket(view, candidates, count, a, b, &packet);
      batch.mask[i] = ShadePacket(view, packet, a, b, &batch.quad[i],
                                  batch.factor[i], batch.material[i]);
      if (!batch.mask[i]) {  // nothing to filter: a black pixel
        float* out = &radiance.at(x, y, 0);
        for (int k = 0; k < 3; ++k) out[k] = 0.0f;
        continue;
      }
      batch.x[i] = x;
      batch.y[i] = y;
      if (++batch.size == ShadeBatch::kCapacity) write_edge_pixels();
    }
    write_edge_pixels();
  }

  Frame frame;
  frame.image = ApplyPhotometric(radiance, photometric);
  frame.depth = std::move(depth);
  frame.camera = camera;
  frame.cam_from_world = cam_from_world;
  if (primitive_ids) *primitive_ids = ids;
  return frame;
}

}  // namespace regnet
