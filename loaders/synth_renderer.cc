#include "loaders/synth_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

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
// uniforms (Irwin-Hall), rescaled to unit variance.
inline float GaussianFromBits(uint64_t bits) {
  float sum = 0.0f;
  for (int k = 0; k < 4; ++k)
    sum += static_cast<float>((bits >> (16 * k)) & 0xFFFF);
  return (sum * (1.0f / 65536.0f) - 2.0f) * 1.7320508f;
}

}  // namespace

ImageRgb8 ApplyPhotometric(const ImageF& radiance,
                           const PhotometricParams& params) {
  REGNET_CHECK(radiance.channels() == 3)
      << "ApplyPhotometric: expected 3 channels, got " << radiance.channels();
  const int w = radiance.width(), h = radiance.height();
  ImageRgb8 out(w, h, 3);
  const bool identity_response = params.gamma == 1.0f;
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
  for (int y = 0; y < h; ++y) {
    const float dy = y + 0.5f - half_h;
    for (int x = 0; x < w; ++x) {
      const float dx = x + 0.5f - half_w;
      const float falloff =
          1.0f - params.vignetting * (dx * dx + dy * dy) * inv_r2;
      const size_t index = static_cast<size_t>(y) * w + x;
      const uint64_t bits =
          params.noise_sigma > 0.0f ? HashPixel(params.noise_seed, index) : 0;
      for (int c = 0; c < 3; ++c) {
        float v =
            (params.gain[c] * radiance.data()[3 * index + c] + params.bias[c]) *
            falloff;
        v = std::clamp(v, 0.0f, 1.0f);
        if (!identity_response) {
          const float f = v * kLut;
          const int i = static_cast<int>(f);
          v = lut[i] + (f - i) * (lut[i + 1] - lut[i]);
        }
        if (params.noise_sigma > 0.0f) {
          // Each channel gets its own bits: rotate the pixel's hash.
          const uint64_t b = c == 0 ? bits : HashPixel(bits, c);
          v += params.noise_sigma * GaussianFromBits(b);
        }
        out.data()[3 * index + c] =
            static_cast<uint8_t>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f);
      }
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

  // Camera-frame direction of the ray through continuous pixel (u, v), with z =
  // 1 so that the ray parameter of a hit is its camera-z depth.
  Eigen::Vector3d Ray(double u, double v) const {
    const double b = (v - camera.cy) / camera.fy;
    const double a = (u - camera.cx - camera.skew * b) / camera.fx;
    return Eigen::Vector3d(a, b, 1.0);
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

bool SynthRenderer::Trace(const View& view, const int* candidates,
                          int num_candidates, const Eigen::Vector3d& direction,
                          Hit* hit) const {
  constexpr double kEps = 1e-9;
  hit->t = std::numeric_limits<double>::infinity();
  hit->primitive = -1;
  // The room (primitive 0), seen from inside: the exit of the slab test.
  {
    const View::Local& l = view.locals[0];
    const Eigen::Vector3d d = l.local_from_cam * direction;
    const Eigen::Vector3d& h = scene_.primitives[0].half_size;
    double t_far = std::numeric_limits<double>::infinity();
    double t_near = -t_far;
    int face = -1;
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0.0) continue;
      const double inv = 1.0 / d[k];
      const double t_lo = (-h[k] - l.origin[k]) * inv;
      const double t_hi = (h[k] - l.origin[k]) * inv;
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
      hit->direction = d;
    }
  }
  for (int c = 0; c < num_candidates; ++c) {
    const int i = candidates[c];
    const SynthPrimitive& p = scene_.primitives[i];
    const View::Local& l = view.locals[i];
    const Eigen::Vector3d d = l.local_from_cam * direction;
    const Eigen::Vector3d& o = l.origin;
    switch (p.shape) {
      case SynthShape::kBox: {
        double t_near = -std::numeric_limits<double>::infinity();
        double t_far = std::numeric_limits<double>::infinity();
        int face = -1;
        bool miss = false;
        for (int k = 0; k < 3 && !miss; ++k) {
          if (d[k] == 0.0) {
            miss = std::abs(o[k]) > p.half_size[k];
            continue;
          }
          const double inv = 1.0 / d[k];
          const double t_lo = (-p.half_size[k] - o[k]) * inv;
          const double t_hi = (p.half_size[k] - o[k]) * inv;
          const double enter = std::min(t_lo, t_hi),
                       leave = std::max(t_lo, t_hi);
          if (enter > t_near) {
            t_near = enter;
            face =
                2 * k +
                (d[k] > 0 ? 0 : 1);  // entering through the face facing the ray
          }
          t_far = std::min(t_far, leave);
        }
        if (!miss && face >= 0 && t_near <= t_far && t_near > kEps &&
            t_near < hit->t) {
          hit->t = t_near;
          hit->primitive = i;
          hit->face = face;
          hit->direction = d;
        }
        break;
      }
      case SynthShape::kPlane: {
        if (d.z() == 0.0) break;
        const double t = -o.z() / d.z();
        if (!(t > kEps && t < hit->t)) break;
        const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
        if (std::abs(x) <= p.half_size.x() && std::abs(y) <= p.half_size.y()) {
          hit->t = t;
          hit->primitive = i;
          hit->face = 0;
          hit->direction = d;
        }
        break;
      }
      case SynthShape::kSphere: {
        const double a = d.squaredNorm();
        const double b = o.dot(d);
        const double cc = o.squaredNorm() - p.radius * p.radius;
        const double disc = b * b - a * cc;
        if (disc < 0.0 || cc < 0.0) break;  // miss, or the camera is inside
        const double t = (-b - std::sqrt(disc)) / a;
        if (t > kEps && t < hit->t) {
          hit->t = t;
          hit->primitive = i;
          hit->face = 0;
          hit->direction = d;
        }
        break;
      }
      case SynthShape::kRoom:
        break;  // only primitive 0 is a room
    }
  }
  return hit->primitive >= 0;
}

Eigen::Vector3f SynthRenderer::Shade(const View& view, const Hit& hit) const {
  const SynthPrimitive& p = scene_.primitives[hit.primitive];
  const View::Local& l = view.locals[hit.primitive];
  const Eigen::Vector3d& d = hit.direction;
  const Eigen::Vector3d x = l.origin + hit.t * d;

  // Surface coordinates (a, b) in scene units, their gradients on the surface,
  // and the normal, all in the primitive's local frame.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d grad_a = Eigen::Vector3d::UnitX();
  Eigen::Vector3d grad_b = Eigen::Vector3d::UnitY();
  double a = 0.0, b = 0.0;
  double lambert = 0.0;
  int material = p.material;
  switch (p.shape) {
    case SynthShape::kRoom:
    case SynthShape::kBox: {
      const int k = hit.face / 2;
      const double sign = (hit.face & 1) ? 1.0 : -1.0;
      const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
      normal = Eigen::Vector3d::Zero();
      // Rooms are lit from inside (inward normal), boxes from outside.
      normal[k] = p.shape == SynthShape::kRoom ? -sign : sign;
      a = x[k1];
      b = x[k2];
      grad_a = Eigen::Vector3d::Unit(k1);
      grad_b = Eigen::Vector3d::Unit(k2);
      lambert = std::max(0.0, normal.dot(l.light));
      material += hit.face;
      break;
    }
    case SynthShape::kPlane:
      normal = Eigen::Vector3d::UnitZ();
      a = x.x();
      b = x.y();
      grad_a = Eigen::Vector3d::UnitX();
      grad_b = Eigen::Vector3d::UnitY();
      // Two-sided and lit alike from both sides, so shading stays
      // view-independent.
      lambert = std::abs(normal.dot(l.light));
      break;
    case SynthShape::kSphere: {
      normal = x / p.radius;
      const double rho = std::max(std::hypot(x.x(), x.y()), 1e-9 * p.radius);
      const double phi = std::atan2(x.y(), x.x());
      const double theta = std::acos(std::clamp(x.z() / p.radius, -1.0, 1.0));
      a = p.radius * phi;
      b = p.radius * theta;
      const double sin_theta = rho / p.radius;
      grad_a = Eigen::Vector3d(-x.y() / rho, x.x() / rho, 0.0) / sin_theta;
      grad_b =
          Eigen::Vector3d(x.z() * x.x() / (p.radius * rho),
                          x.z() * x.y() / (p.radius * rho), -rho / p.radius);
      lambert = std::max(0.0, normal.dot(l.light));
      break;
    }
  }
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

  const Texture& texture = *mc.texture;
  // Wrap s, t into one period first so float texture coordinates stay exact.
  const float sf =
      static_cast<float>(s - FloorFast(s * mc.inv_width) * mc.width);
  const float tf =
      static_cast<float>(t - FloorFast(t * mc.inv_height) * mc.height);
  const Eigen::Vector3f texel = texture.Sample(
      sf, tf, static_cast<float>(grad_s.dot(dxdp)),
      static_cast<float>(grad_t.dot(dxdp)),
      static_cast<float>(grad_s.dot(dydp)),
      static_cast<float>(grad_t.dot(dydp)), options_.max_anisotropic_taps);
  const float shading =
      static_cast<float>(scene_.ambient + scene_.diffuse * lambert);
  return ((m.color_matrix * texel + m.color_offset) * shading).cwiseMax(0.0f);
}

ImageF SynthRenderer::RenderDepth(const PinholeCamera& camera,
                                  const Rigid3d& cam_from_world, int width,
                                  int height) const {
  const View view = MakeView(camera, cam_from_world, width, height);
  ImageF depth(width, height, 1, 0.0f);
  Hit hit;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const auto& candidates = view.TileOf(x, y, options_.tile_size);
      if (Trace(view, candidates.data(), static_cast<int>(candidates.size()),
                view.Ray(x + 0.5, y + 0.5), &hit)) {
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
  Hit hit;
  for (int ty = 0; ty < view.tiles_y; ++ty) {
    for (int tx = 0; tx < view.tiles_x; ++tx) {
      const auto& candidates =
          view.tile_objects[static_cast<size_t>(ty) * view.tiles_x + tx];
      const int n = static_cast<int>(candidates.size());
      for (int y = ty * ts; y < std::min(height, (ty + 1) * ts); ++y) {
        for (int x = tx * ts; x < std::min(width, (tx + 1) * ts); ++x) {
          const Eigen::Vector3d ray = view.Ray(x + 0.5, y + 0.5);
          if (!Trace(view, candidates.data(), n, ray, &hit)) continue;
          depth.at(x, y) = static_cast<float>(hit.t);
          ids.at(x, y) = static_cast<uint16_t>(8 * hit.primitive + hit.face);
          const Eigen::Vector3f c = Shade(view, hit);
          for (int k = 0; k < 3; ++k) radiance.at(x, y, k) = c[k];
        }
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
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        if (!edge[static_cast<size_t>(y) * width + x]) continue;
        const auto& candidates = view.TileOf(x, y, ts);
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        for (const auto& offset : kOffsets) {
          const Eigen::Vector3d ray =
              view.Ray(x + 0.5 + offset[0], y + 0.5 + offset[1]);
          if (Trace(view, candidates.data(),
                    static_cast<int>(candidates.size()), ray, &hit)) {
            sum += Shade(view, hit);
          }
        }
        for (int k = 0; k < 3; ++k) radiance.at(x, y, k) = 0.25f * sum[k];
      }
    }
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
