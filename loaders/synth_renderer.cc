#include "loaders/synth_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "core/check.h"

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

// floor() without a libm call, for |x| < 2^62.
inline double FloorFast(double x) {
  const double i = static_cast<double>(static_cast<int64_t>(x));
  return i - (x < i ? 1.0 : 0.0);
}

inline uint64_t HashPixel(uint64_t seed, uint64_t index) {
  uint64_t z = seed + index * 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Approximately standard normal from 64 random bits: the sum of four 16-bit
// uniforms (Irwin-Hall), rescaled to unit variance. The sum is at most
// 4 * 65535 < 2^24, so adding in integers and converting once gives the same
// float as adding the four converted values.
inline float GaussianFromBits(uint64_t bits) {
  const uint32_t sum = static_cast<uint32_t>(bits & 0xFFFF) +
                       static_cast<uint32_t>((bits >> 16) & 0xFFFF) +
                       static_cast<uint32_t>((bits >> 32) & 0xFFFF) +
                       static_cast<uint32_t>(bits >> 48);
  return (static_cast<float>(sum) * (1.0f / 65536.0f) - 2.0f) * 1.7320508f;
}

inline float Clamp01(float v) { return std::clamp(v, 0.0f, 1.0f); }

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
  // Each channel gets its own bits: the pixel's hash, then rehashed.
  const auto noise_bits = [&](size_t index, uint64_t bits[3]) {
    bits[0] = HashPixel(params.noise_seed, index);
    bits[1] = HashPixel(bits[0], 1);
    bits[2] = HashPixel(bits[0], 2);
  };
  const auto apply = [&](size_t index, float falloff) {
    uint64_t bits[3] = {0, 0, 0};
    if (noise) noise_bits(index, bits);
    for (int c = 0; c < 3; ++c) {
      float v = Clamp01((params.gain[c] * in[3 * index + c] + params.bias[c]) *
                        falloff);
      if (!identity_response) {
        const float f = v * kLut;
        const int i = static_cast<int>(f);
        v = lut[i] + (f - i) * (lut[i + 1] - lut[i]);
      }
      if (noise) v += params.noise_sigma * GaussianFromBits(bits[c]);
      dst[3 * index + c] = static_cast<uint8_t>(Clamp01(v) * 255.0f + 0.5f);
    }
  };
#if defined(__SSE2__)
  // Four pixels (12 interleaved channel values in 3 registers) at a time, with
  // per lane the float operations of `apply`, so the bytes are the same.
  const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
  const auto clamp01 = [&](__m128 v) {  // std::clamp(v, 0, 1)
    const __m128 upper = _mm_cmplt_ps(one, v);
    v = _mm_or_ps(_mm_and_ps(upper, one), _mm_andnot_ps(upper, v));
    return _mm_andnot_ps(_mm_cmplt_ps(v, zero), v);
  };
  // Of the 12 values of a 4-pixel block, value k has channel k % 3; register
  // g holds values 4g .. 4g + 3.
  const auto pattern = [](const Eigen::Vector3f& p, int first) {
    return _mm_setr_ps(p[first % 3], p[(first + 1) % 3], p[(first + 2) % 3],
                       p[first % 3]);
  };
  const __m128 gain[3] = {pattern(params.gain, 0), pattern(params.gain, 1),
                          pattern(params.gain, 2)};
  const __m128 bias[3] = {pattern(params.bias, 0), pattern(params.bias, 1),
                          pattern(params.bias, 2)};
  const __m128 vignetting = _mm_set1_ps(params.vignetting);
  const __m128 inv_r2_4 = _mm_set1_ps(inv_r2);
  const __m128 sigma = _mm_set1_ps(params.noise_sigma);
#endif
  for (int y = 0; y < h; ++y) {
    const float dy = y + 0.5f - half_h;
    const float dy2 = dy * dy;
    const size_t row = static_cast<size_t>(y) * w;
    int x = 0;
#if defined(__SSE2__)
    const __m128 dy2_4 = _mm_set1_ps(dy2);
    for (; x + 4 <= w; x += 4) {
      const size_t index = row + x;
      const __m128 falloff = _mm_sub_ps(
          one, _mm_mul_ps(_mm_mul_ps(vignetting,
                                     _mm_add_ps(_mm_loadu_ps(&dx2[x]), dy2_4)),
                          inv_r2_4));
      // Per value, the falloff of its pixel: pixels 0001, 1122, 2333.
      const __m128 f[3] = {_mm_shuffle_ps(falloff, falloff, 0x40),
                           _mm_shuffle_ps(falloff, falloff, 0xA5),
                           _mm_shuffle_ps(falloff, falloff, 0xFE)};
      alignas(16) float gauss[12];
      if (noise) {
        for (int p = 0; p < 4; ++p) {
          uint64_t bits[3];
          noise_bits(index + p, bits);
          for (int c = 0; c < 3; ++c)
            gauss[3 * p + c] = GaussianFromBits(bits[c]);
        }
      }
      alignas(16) int32_t bytes[12];
      for (int g = 0; g < 3; ++g) {
        __m128 v = clamp01(_mm_mul_ps(
            _mm_add_ps(
                _mm_mul_ps(gain[g], _mm_loadu_ps(in + 3 * index + 4 * g)),
                bias[g]),
            f[g]));
        if (!identity_response) {
          const __m128 fl =
              _mm_mul_ps(v, _mm_set1_ps(static_cast<float>(kLut)));
          const __m128i i = _mm_cvttps_epi32(fl);
          alignas(16) int32_t is[4];
          _mm_store_si128(reinterpret_cast<__m128i*>(is), i);
          const __m128 l0 =
              _mm_setr_ps(lut[is[0]], lut[is[1]], lut[is[2]], lut[is[3]]);
          const __m128 l1 = _mm_setr_ps(lut[is[0] + 1], lut[is[1] + 1],
                                        lut[is[2] + 1], lut[is[3] + 1]);
          v = _mm_add_ps(l0, _mm_mul_ps(_mm_sub_ps(fl, _mm_cvtepi32_ps(i)),
                                        _mm_sub_ps(l1, l0)));
        }
        if (noise) {
          v = _mm_add_ps(v, _mm_mul_ps(sigma, _mm_load_ps(gauss + 4 * g)));
        }
        const __m128i q = _mm_cvttps_epi32(_mm_add_ps(
            _mm_mul_ps(clamp01(v), _mm_set1_ps(255.0f)), _mm_set1_ps(0.5f)));
        _mm_store_si128(reinterpret_cast<__m128i*>(bytes + 4 * g), q);
      }
      for (int k = 0; k < 12; ++k) {
        dst[3 * index + k] = static_cast<uint8_t>(bytes[k]);
      }
    }
#endif
    for (; x < w; ++x) {
      apply(row + x, 1.0f - params.vignetting * (dx2[x] + dy2) * inv_r2);
    }
  }
  return out;
}

// ---------------------------------------------------------------------------
// Ray casting

void SynthRenderOptions::Check() const {
  REGNET_CHECK(max_anisotropic_taps >= 1 && max_anisotropic_taps <= 16)
      << "anisotropic taps must be in [1, 16], got " << max_anisotropic_taps;
  REGNET_CHECK(tile_size >= 1) << "tile size must be >= 1, got " << tile_size;
}

struct SynthRenderer::View {
  PinholeCamera camera;
  int width = 0;
  int height = 0;
  // How one planar face (room / box face, rectangle) is shaded in this view:
  // its normal is +-axis k of the local frame, its surface coordinates (a, b)
  // are local axes k1, k2.
  struct Face {
    int k = 2, k1 = 0, k2 = 1;
    double normal_sign = 1.0;
    int material = 0;
    // ambient + diffuse * Lambert term (the light is directional, so one value
    // per face and view).
    float shading = 1.0f;
  };
  // Per primitive: rotation from the camera frame to the primitive's local
  // frame, the camera centre in local coordinates, the light direction in local
  // coordinates.
  struct Local {
    Eigen::Matrix3d local_from_cam;
    Eigen::Vector3d origin;
    Eigen::Vector3d light;
    // The ray direction differentials of one pixel step, in local coordinates.
    Eigen::Vector3d ddx = Eigen::Vector3d::Zero();
    Eigen::Vector3d ddy = Eigen::Vector3d::Zero();
    // Room / box slabs: -half_size - origin and half_size - origin.
    double slab_lo[3] = {0, 0, 0};
    double slab_hi[3] = {0, 0, 0};
    // Sphere: |origin|^2 - radius^2 (< 0: the camera is inside).
    double sphere_c = 0.0;
    // Room / box: 6 faces; plane: face 0; sphere: none.
    Face faces[6];
  };
  std::vector<Local> locals;
  // Objects (primitive indices >= 1) whose projection may touch each tile.
  int tiles_x = 0;
  int tiles_y = 0;
  std::vector<std::vector<int>> tile_objects;
  // Ray direction differentials in the camera frame (per pixel step in x and
  // y).
  Eigen::Vector3d ddx_cam;
  Eigen::Vector3d ddy_cam;

  // Camera-frame direction (a, b, 1) of the ray through continuous pixel
  // (u, v), with z = 1 so that the ray parameter of a hit is its camera-z
  // depth.
  double RayB(double v) const { return (v - camera.cy) / camera.fy; }
  double RayA(double u, double b) const {
    return (u - camera.cx - camera.skew * b) / camera.fx;
  }
  // a of the centre of pixel column x in a row with ray b (`table`: RayA of
  // the column centres for b = 0).
  double PixelRayA(const std::vector<double>& table, int x, double b) const {
    return camera.skew == 0.0 ? table[x] : RayA(x + 0.5, b);
  }
  const std::vector<int>& TileOf(int x, int y, int tile_size) const {
    return tile_objects[static_cast<size_t>(y / tile_size) * tiles_x +
                        x / tile_size];
  }
};

struct SynthRenderer::Hit {
  double t = std::numeric_limits<double>::infinity();
  int primitive = -1;
  int face = 0;
  // The ray direction in the hit primitive's local frame.
  Eigen::Vector3d direction;
};

SynthRenderer::SynthRenderer(const SynthScene& scene, const TextureBank& bank,
                             const SynthRenderOptions& options)
    : scene_(scene), bank_(bank), options_(options) {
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
  for (const auto& p : scene_.primitives) {
    View::Local local;
    const Eigen::Matrix3d local_from_world = p.world_from_local.transpose();
    local.local_from_cam = local_from_world * world_from_cam;
    local.origin = local_from_world * (center - p.center);
    local.light = local_from_world * scene_.light_direction;
    for (int k = 0; k < 3; ++k) {
      local.slab_lo[k] = -p.half_size[k] - local.origin[k];
      local.slab_hi[k] = p.half_size[k] - local.origin[k];
    }
    local.sphere_c = local.origin.squaredNorm() - p.radius * p.radius;
    // Per-face shading constants. The normal is a signed unit axis, so the
    // products below are the ones a general dot product would give.
    const bool boxy =
        p.shape == SynthShape::kRoom || p.shape == SynthShape::kBox;
    for (int face = 0; face < (boxy ? 6 : 1); ++face) {
      View::Face& f = local.faces[face];
      Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
      double lambert = 0.0;
      if (boxy) {
        f.k = face / 2;
        const double sign = (face & 1) ? 1.0 : -1.0;
        f.k1 = (f.k + 1) % 3;
        f.k2 = (f.k + 2) % 3;
        normal = Eigen::Vector3d::Zero();
        // Rooms are lit from inside (inward normal), boxes from outside.
        normal[f.k] = p.shape == SynthShape::kRoom ? -sign : sign;
        f.normal_sign = normal[f.k];
        lambert = std::max(0.0, normal.dot(local.light));
        f.material = p.material + face;
      } else if (p.shape == SynthShape::kPlane) {
        // Two-sided and lit alike from both sides, so shading stays
        // view-independent.
        lambert = std::abs(normal.dot(local.light));
        f.material = p.material;
      }
      f.shading = static_cast<float>(scene_.ambient + scene_.diffuse * lambert);
    }
    view.locals.push_back(local);
  }
  view.ddx_cam = Eigen::Vector3d(1.0 / camera.fx, 0.0, 0.0);
  view.ddy_cam = Eigen::Vector3d(-camera.skew / (camera.fx * camera.fy),
                                 1.0 / camera.fy, 0.0);
  for (auto& local : view.locals) {
    local.ddx = local.local_from_cam * view.ddx_cam;
    local.ddy = local.local_from_cam * view.ddy_cam;
  }

  // Tile culling: the projection of a convex set in front of the camera lies in
  // the convex hull of its projected corners, so their bounding box is
  // conservative. An object reaching behind the near plane goes to every tile.
  const int ts = options_.tile_size;
  view.tiles_x = (width + ts - 1) / ts;
  view.tiles_y = (height + ts - 1) / ts;
  view.tile_objects.assign(static_cast<size_t>(view.tiles_x) * view.tiles_y,
                           {});
  for (int i = 1; i < static_cast<int>(scene_.primitives.size()); ++i) {
    const SynthPrimitive& p = scene_.primitives[i];
    std::vector<Eigen::Vector3d> corners;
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
    for (int ty = ty0; ty <= ty1; ++ty) {
      for (int tx = tx0; tx <= tx1; ++tx) {
        view.tile_objects[static_cast<size_t>(ty) * view.tiles_x + tx]
            .push_back(i);
      }
    }
  }
  return view;
}

namespace {

// local_from_cam * (a, b, 1), summed in the order Eigen's fixed-size product
// uses (rows 0 and 1: (m0 a + m1 b) + m2; row 2: m0 a + (m1 b + m2)), so the
// scalar code reproduces the Eigen-based renderer bit for bit.
inline void LocalDirection(const Eigen::Matrix3d& m, double a, double b,
                           double d[3]) {
  d[0] = (m(0, 0) * a + m(0, 1) * b) + m(0, 2);
  d[1] = (m(1, 0) * a + m(1, 1) * b) + m(1, 2);
  d[2] = m(2, 0) * a + (m(2, 1) * b + m(2, 2));
}

}  // namespace

bool SynthRenderer::Trace(const View& view, const int* candidates,
                          int num_candidates, double ray_a, double ray_b,
                          Hit* hit) const {
  constexpr double kEps = 1e-9;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  hit->t = kInf;
  hit->primitive = -1;
  double best_d[3] = {0, 0, 0};
  // The room (primitive 0), seen from inside: the exit of the slab test.
  {
    const View::Local& l = view.locals[0];
    double d[3];
    LocalDirection(l.local_from_cam, ray_a, ray_b, d);
    double t_far = kInf;
    double t_near = -t_far;
    int face = -1;
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0.0) continue;
      const double inv = 1.0 / d[k];
      const double t_lo = l.slab_lo[k] * inv;
      const double t_hi = l.slab_hi[k] * inv;
      const double enter = std::min(t_lo, t_hi), leave = std::max(t_lo, t_hi);
      t_near = std::max(t_near, enter);
      if (leave < t_far) {
        t_far = leave;
        face = 2 * k + (d[k] > 0 ? 1 : 0);
      }
    }
    if (face >= 0 && t_near < t_far && t_far > kEps) {
      hit->t = t_far;
      hit->primitive = 0;
      hit->face = face;
      best_d[0] = d[0];
      best_d[1] = d[1];
      best_d[2] = d[2];
    }
  }
  for (int c = 0; c < num_candidates; ++c) {
    const int i = candidates[c];
    const SynthPrimitive& p = scene_.primitives[i];
    const View::Local& l = view.locals[i];
    double d[3];
    LocalDirection(l.local_from_cam, ray_a, ray_b, d);
    const double* o = l.origin.data();
    switch (p.shape) {
      case SynthShape::kBox: {
        // Slab test. t_near only grows and t_far only shrinks, so the loop may
        // stop as soon as the hit is impossible (same result, fewer divisions).
        double t_near = -kInf;
        double t_far = kInf;
        int face = -1;
        bool miss = false;
        for (int k = 0; k < 3; ++k) {
          if (d[k] == 0.0) {
            if (std::abs(o[k]) > p.half_size[k]) {
              miss = true;
              break;
            }
            continue;
          }
          const double inv = 1.0 / d[k];
          const double t_lo = l.slab_lo[k] * inv;
          const double t_hi = l.slab_hi[k] * inv;
          const double enter = std::min(t_lo, t_hi),
                       leave = std::max(t_lo, t_hi);
          if (enter > t_near) {
            t_near = enter;
            // Entering through the face facing the ray.
            face = 2 * k + (d[k] > 0 ? 0 : 1);
          }
          t_far = std::min(t_far, leave);
          if (t_near > t_far || t_far <= kEps || t_near >= hit->t) {
            miss = true;
            break;
          }
        }
        if (!miss && face >= 0 && t_near <= t_far && t_near > kEps &&
            t_near < hit->t) {
          hit->t = t_near;
          hit->primitive = i;
          hit->face = face;
          best_d[0] = d[0];
          best_d[1] = d[1];
          best_d[2] = d[2];
        }
        break;
      }
      case SynthShape::kPlane: {
        if (d[2] == 0.0) break;
        const double t = -o[2] / d[2];
        if (!(t > kEps && t < hit->t)) break;
        const double x = o[0] + t * d[0], y = o[1] + t * d[1];
        if (std::abs(x) <= p.half_size.x() && std::abs(y) <= p.half_size.y()) {
          hit->t = t;
          hit->primitive = i;
          hit->face = 0;
          best_d[0] = d[0];
          best_d[1] = d[1];
          best_d[2] = d[2];
        }
        break;
      }
      case SynthShape::kSphere: {
        const double a = (d[0] * d[0] + d[1] * d[1]) + d[2] * d[2];
        const double b = (o[0] * d[0] + o[1] * d[1]) + o[2] * d[2];
        const double cc = l.sphere_c;
        const double disc = b * b - a * cc;
        if (disc < 0.0 || cc < 0.0) break;  // miss, or the camera is inside
        const double t = (-b - std::sqrt(disc)) / a;
        if (t > kEps && t < hit->t) {
          hit->t = t;
          hit->primitive = i;
          hit->face = 0;
          best_d[0] = d[0];
          best_d[1] = d[1];
          best_d[2] = d[2];
        }
        break;
      }
      case SynthShape::kRoom:
        break;  // only primitive 0 is a room
    }
  }
  hit->direction = Eigen::Vector3d(best_d[0], best_d[1], best_d[2]);
  return hit->primitive >= 0;
}

void SynthRenderer::Prepare(const View& view, const Hit& hit,
                            Texture::Request* request, Shading* shading) const {
  if (scene_.primitives[hit.primitive].shape != SynthShape::kSphere) {
    PrepareFace(view, hit, request, shading);
    return;
  }
  const SynthPrimitive& p = scene_.primitives[hit.primitive];
  const View::Local& l = view.locals[hit.primitive];
  const Eigen::Vector3d& d = hit.direction;
  const Eigen::Vector3d x = l.origin + hit.t * d;

  // Surface coordinates (a, b) in scene units (longitude / latitude arc
  // lengths), their gradients on the surface, and the normal, all in the
  // primitive's local frame.
  const Eigen::Vector3d normal = x / p.radius;
  const double rho = std::max(std::hypot(x.x(), x.y()), 1e-9 * p.radius);
  const double phi = std::atan2(x.y(), x.x());
  const double theta = std::acos(std::clamp(x.z() / p.radius, -1.0, 1.0));
  const double a = p.radius * phi;
  const double b = p.radius * theta;
  const double sin_theta = rho / p.radius;
  const Eigen::Vector3d grad_a =
      Eigen::Vector3d(-x.y() / rho, x.x() / rho, 0.0) / sin_theta;
  const Eigen::Vector3d grad_b =
      Eigen::Vector3d(x.z() * x.x() / (p.radius * rho),
                      x.z() * x.y() / (p.radius * rho), -rho / p.radius);
  const double lambert = std::max(0.0, normal.dot(l.light));
  const int material = p.material;
  const SynthMaterial& m = scene_.materials[material];
  const MaterialCache& mc = materials_[material];
  const double cs = mc.cos_scale, sn = mc.sin_scale;
  const double s = cs * a - sn * b + m.offset.x();
  const double t = sn * a + cs * b + m.offset.y();
  const Eigen::Vector3d grad_s = cs * grad_a - sn * grad_b;
  const Eigen::Vector3d grad_t = sn * grad_a + cs * grad_b;

  // Ray differentials: the hit point moves in the tangent plane by
  // dX = t (dd - (n . dd) / (n . d) d) for a direction change dd.
  const double nd = normal.dot(d);
  const double inv_nd =
      1.0 / (std::abs(nd) > 1e-6 ? nd : (nd < 0 ? -1e-6 : 1e-6));
  const Eigen::Vector3d dxdp = hit.t * (l.ddx - normal.dot(l.ddx) * inv_nd * d);
  const Eigen::Vector3d dydp = hit.t * (l.ddy - normal.dot(l.ddy) * inv_nd * d);

  request->texture = mc.texture;
  // Wrap s, t into one period first so float texture coordinates stay exact.
  request->s = static_cast<float>(s - FloorFast(s * mc.inv_width) * mc.width);
  request->t = static_cast<float>(t - FloorFast(t * mc.inv_height) * mc.height);
  request->dsdx = static_cast<float>(grad_s.dot(dxdp));
  request->dtdx = static_cast<float>(grad_t.dot(dxdp));
  request->dsdy = static_cast<float>(grad_s.dot(dydp));
  request->dtdy = static_cast<float>(grad_t.dot(dydp));
  shading->material = material;
  shading->factor =
      static_cast<float>(scene_.ambient + scene_.diffuse * lambert);
}

void SynthRenderer::PrepareFace(const View& view, const Hit& hit,
                                Texture::Request* request,
                                Shading* shading) const {
  // The general formulas of Prepare() with the normal a signed unit axis and
  // the surface gradients unit axes: every product with a zero component drops
  // out exactly, so this is the same arithmetic with fewer operations.
  const View::Local& l = view.locals[hit.primitive];
  const View::Face& f = l.faces[hit.face];
  const double* d = hit.direction.data();
  const double* o = l.origin.data();
  const double t_hit = hit.t;
  const int k = f.k, k1 = f.k1, k2 = f.k2;
  // Surface coordinates in scene units: the hit point's in-face axes.
  const double a = o[k1] + t_hit * d[k1];
  const double b = o[k2] + t_hit * d[k2];
  const SynthMaterial& m = scene_.materials[f.material];
  const MaterialCache& mc = materials_[f.material];
  const double cs = mc.cos_scale, sn = mc.sin_scale;
  const double s = cs * a - sn * b + m.offset.x();
  const double t = sn * a + cs * b + m.offset.y();

  // Ray differentials: the hit point moves in the tangent plane by
  // dX = t (dd - (n . dd) / (n . d) d) for a direction change dd.
  const double nd = f.normal_sign * d[k];
  const double inv_nd =
      1.0 / (std::abs(nd) > 1e-6 ? nd : (nd < 0 ? -1e-6 : 1e-6));
  const double sx = f.normal_sign * l.ddx[k] * inv_nd;
  const double sy = f.normal_sign * l.ddy[k] * inv_nd;
  const double dxdp1 = t_hit * (l.ddx[k1] - sx * d[k1]);
  const double dxdp2 = t_hit * (l.ddx[k2] - sx * d[k2]);
  const double dydp1 = t_hit * (l.ddy[k1] - sy * d[k1]);
  const double dydp2 = t_hit * (l.ddy[k2] - sy * d[k2]);

  request->texture = mc.texture;
  // Wrap s, t into one period first so float texture coordinates stay exact.
  request->s = static_cast<float>(s - FloorFast(s * mc.inv_width) * mc.width);
  request->t = static_cast<float>(t - FloorFast(t * mc.inv_height) * mc.height);
  request->dsdx = static_cast<float>(cs * dxdp1 - sn * dxdp2);
  request->dtdx = static_cast<float>(sn * dxdp1 + cs * dxdp2);
  request->dsdy = static_cast<float>(cs * dydp1 - sn * dydp2);
  request->dtdy = static_cast<float>(sn * dydp1 + cs * dydp2);
  shading->material = f.material;
  shading->factor = f.shading;
}

Eigen::Vector3f SynthRenderer::Finish(const Shading& shading,
                                      const Eigen::Vector3f& texel) const {
  const SynthMaterial& m = scene_.materials[shading.material];
  return ((m.color_matrix * texel + m.color_offset) * shading.factor)
      .cwiseMax(0.0f);
}

void SynthRenderer::SampleBatch(Batch* batch) const {
  const int n = static_cast<int>(batch->requests.size());
  batch->texels.resize(n);
  Texture::SampleBatch(batch->requests.data(), n, options_.max_anisotropic_taps,
                       batch->texels.data());
}

void SynthRenderer::RayTable(const View& view, std::vector<double>* ray_a,
                             std::vector<double>* ray_b) const {
  // Pixel-centre rays (x + 0.5, y + 0.5): b depends on the row only and, for
  // a camera without skew, a on the column only (skew * b is then +-0, which
  // leaves the difference unchanged), so each is computed once. With skew,
  // PixelRayA computes a per pixel.
  ray_b->resize(view.height);
  ray_a->resize(view.width);
  for (int y = 0; y < view.height; ++y) (*ray_b)[y] = view.RayB(y + 0.5);
  for (int x = 0; x < view.width; ++x) (*ray_a)[x] = view.RayA(x + 0.5, 0.0);
}

ImageF SynthRenderer::RenderDepth(const PinholeCamera& camera,
                                  const Rigid3d& cam_from_world, int width,
                                  int height) const {
  const View view = MakeView(camera, cam_from_world, width, height);
  std::vector<double> ray_a, ray_b;
  RayTable(view, &ray_a, &ray_b);
  ImageF depth(width, height, 1, 0.0f);
  Hit hit;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const auto& candidates = view.TileOf(x, y, options_.tile_size);
      if (Trace(view, candidates.data(), static_cast<int>(candidates.size()),
                view.PixelRayA(ray_a, x, ray_b[y]), ray_b[y], &hit)) {
        depth.at(x, y) = static_cast<float>(hit.t);
      }
    }
  }
  return depth;
}

Frame SynthRenderer::Render(const PinholeCamera& camera,
                            const Rigid3d& cam_from_world, int width,
                            int height, const PhotometricParams& photometric,
                            Image<uint16_t>* primitive_ids) const {
  const View view = MakeView(camera, cam_from_world, width, height);
  ImageF radiance(width, height, 3, 0.0f);
  ImageF depth(width, height, 1, 0.0f);
  Image<uint16_t> ids(width, height, 1, 0xFFFF);
  const int ts = options_.tile_size;
  std::vector<double> ray_a, ray_b;
  RayTable(view, &ray_a, &ray_b);
  Hit hit;
  // Hits are traced a tile at a time and their texture lookups made in one
  // batch; `owners` holds the pixel index of each lookup.
  Batch batch;
  std::vector<int> owners;
  for (int ty = 0; ty < view.tiles_y; ++ty) {
    for (int tx = 0; tx < view.tiles_x; ++tx) {
      const auto& candidates =
          view.tile_objects[static_cast<size_t>(ty) * view.tiles_x + tx];
      const int n = static_cast<int>(candidates.size());
      batch.Clear();
      owners.clear();
      for (int y = ty * ts; y < std::min(height, (ty + 1) * ts); ++y) {
        for (int x = tx * ts; x < std::min(width, (tx + 1) * ts); ++x) {
          if (!Trace(view, candidates.data(), n,
                     view.PixelRayA(ray_a, x, ray_b[y]), ray_b[y], &hit))
            continue;
          depth.at(x, y) = static_cast<float>(hit.t);
          ids.at(x, y) = static_cast<uint16_t>(8 * hit.primitive + hit.face);
          batch.requests.emplace_back();
          batch.shadings.emplace_back();
          Prepare(view, hit, &batch.requests.back(), &batch.shadings.back());
          owners.push_back(y * width + x);
        }
      }
      SampleBatch(&batch);
      for (size_t i = 0; i < owners.size(); ++i) {
        const Eigen::Vector3f c = Finish(batch.shadings[i], batch.texels[i]);
        float* out = radiance.data() + 3 * static_cast<size_t>(owners[i]);
        for (int k = 0; k < 3; ++k) out[k] = c[k];
      }
    }
  }

  if (options_.antialias_edges) {
    // Pixels on a primitive or face boundary get the mean of 4 rotated-grid
    // sub-pixel samples; the centre-ray depth is kept.
    std::vector<uint8_t> edge(static_cast<size_t>(width) * height, 0);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const uint16_t id = ids.at(x, y);
        if (x + 1 < width && ids.at(x + 1, y) != id) {
          edge[static_cast<size_t>(y) * width + x] = 1;
          edge[static_cast<size_t>(y) * width + x + 1] = 1;
        }
        if (y + 1 < height && ids.at(x, y + 1) != id) {
          edge[static_cast<size_t>(y) * width + x] = 1;
          edge[static_cast<size_t>(y + 1) * width + x] = 1;
        }
      }
    }
    static const double kOffsets[4][2] = {
        {-0.125, -0.375}, {0.375, -0.125}, {0.125, 0.375}, {-0.375, 0.125}};
    // Edge pixels are gathered a chunk at a time; each owns the lookups of
    // its sub-samples that hit, summed in offset order.
    constexpr int kChunk = 64;
    std::vector<int> pixels;
    batch.Clear();
    owners.clear();
    const auto flush = [&]() {
      SampleBatch(&batch);
      size_t next = 0;
      for (const int pixel : pixels) {
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        for (; next < owners.size() && owners[next] == pixel; ++next) {
          sum += Finish(batch.shadings[next], batch.texels[next]);
        }
        float* out = radiance.data() + 3 * static_cast<size_t>(pixel);
        for (int k = 0; k < 3; ++k) out[k] = 0.25f * sum[k];
      }
      batch.Clear();
      owners.clear();
      pixels.clear();
    };
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const int pixel = y * width + x;
        if (!edge[pixel]) continue;
        const auto& candidates = view.TileOf(x, y, ts);
        for (const auto& offset : kOffsets) {
          const double b = view.RayB(y + 0.5 + offset[1]);
          const double a = view.RayA(x + 0.5 + offset[0], b);
          if (Trace(view, candidates.data(),
                    static_cast<int>(candidates.size()), a, b, &hit)) {
            batch.requests.emplace_back();
            batch.shadings.emplace_back();
            Prepare(view, hit, &batch.requests.back(), &batch.shadings.back());
            owners.push_back(pixel);
          }
        }
        pixels.push_back(pixel);
        if (static_cast<int>(pixels.size()) == kChunk) flush();
      }
    }
    flush();
  }

  Frame frame;
  frame.image = ApplyPhotometric(radiance, photometric);
  frame.depth = std::move(depth);
  frame.camera = camera;
  frame.cam_from_world = cam_from_world;
  if (primitive_ids) *primitive_ids = std::move(ids);
  return frame;
}

}  // namespace regnet
