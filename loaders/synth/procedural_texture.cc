#include "loaders/synth/procedural_texture.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/util/check.h"
#include "core/util/file_util.h"
#include "loaders/synth/cpu_dispatch.h"
#include "loaders/synth/simd_lanes.h"
#if defined(__SSE2__)
#include "loaders/synth/texture_lanes.h"
#endif

namespace regnet {

// ---------------------------------------------------------------------------
// SynthRandom

uint64_t SynthRandom::Mix(uint64_t seed, uint64_t index) {
  // Two rounds of the SplitMix64 finaliser over (seed, index).
  uint64_t z = seed * 0x9E3779B97F4A7C15ull + index + 0x632BE59BD9B4E019ull;
  for (int round = 0; round < 2; ++round) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    z += index * 0xD1B54A32D192ED03ull;
  }
  return z;
}

uint64_t SynthRandom::Next() {
  uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double SynthRandom::Uniform() {
  return static_cast<double>(Next() >> 11) * (1.0 / 9007199254740992.0);
}

int SynthRandom::UniformInt(int lo, int hi) {
  REGNET_CHECK(hi >= lo) << "UniformInt: empty range [" << lo << ", " << hi
                         << "]";
  const uint64_t span = static_cast<uint64_t>(hi - lo) + 1;
  return lo + static_cast<int>(Next() % span);
}

double SynthRandom::Normal() {
  const double u1 = 1.0 - Uniform();  // (0, 1]
  const double u2 = Uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

Eigen::Vector3d SynthRandom::UnitVector() {
  const double z = Uniform(-1.0, 1.0);
  const double phi = Uniform(0.0, 2.0 * M_PI);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z);
}

// ---------------------------------------------------------------------------
// Texture

namespace {

bool IsPowerOfTwo(int n) { return n >= 1 && (n & (n - 1)) == 0; }

// floor() without a libm call (baseline x86-64 has no rounding instruction);
// valid for |x| < 2^31, which texture coordinates are.
inline int FloorToInt(float x) {
  const int i = static_cast<int>(x);
  return i - (x < static_cast<float>(i) ? 1 : 0);
}

// Texel coordinates are bounded before they become indices: a footprint at a
// grazing angle can spread its taps billions of texels apart, and wrapped
// texture coordinates are no use that far out anyway. std::min / std::max in
// this order keep a NaN, as _mm_min_ps / _mm_max_ps with the bound first do.
inline float BoundTexelCoordinate(float x) {
  return std::min(std::max(x, -Texture::kMaxTexelCoordinate),
                  Texture::kMaxTexelCoordinate);
}

// log2 for x >= 1 to about 0.01: exponent bits plus a quadratic in the mantissa
// (a mip level needs no more, and std::log2 is a large part of a lookup's
// cost).
inline float FastLog2(float x) {
  uint32_t bits;
  std::memcpy(&bits, &x, sizeof(bits));
  const float exponent = static_cast<float>(static_cast<int>(bits >> 23) - 128);
  bits = (bits & 0x007FFFFFu) | 0x3F800000u;
  float m;
  std::memcpy(&m, &bits, sizeof(m));  // mantissa in [1, 2)
  return exponent + (-0.34484843f * m + 2.02466578f) * m - 0.67487759f;
}

// std::lround(clamp(v) * 255) without the libm call: the product is a float in
// [0, 255], so adding 0.5 in double is exact and truncation rounds half up,
// which is lround's half away from zero for non-negative values.
uint8_t ToByte(float v) {
  const float scaled = std::clamp(v, 0.0f, 1.0f) * 255.0f;
  return static_cast<uint8_t>(
      static_cast<int>(static_cast<double>(scaled) + 0.5));
}

}  // namespace

Texture::Texture(const ImageF& rgb) {
  REGNET_CHECK(rgb.channels() == 3)
      << "texture: expected 3 channels, got " << rgb.channels();
  REGNET_CHECK(IsPowerOfTwo(rgb.width()) && IsPowerOfTwo(rgb.height()))
      << "texture: sides must be powers of two, got " << rgb.width() << "x"
      << rgb.height();
  // SampleQuad forms texel row offsets with 16-bit multiplies.
  REGNET_CHECK(rgb.width() <= 16384 && rgb.height() <= 16384)
      << "texture: sides must be at most 16384, got " << rgb.width() << "x"
      << rgb.height();
  // Level 0 is read in place; each coarser level's floats replace the
  // previous ones (written in full, so left uninitialised).
  const float* current = rgb.data();
  std::unique_ptr<float[]> storage;
  int w = rgb.width();
  int h = rgb.height();
  while (true) {
    Level level;
    level.width = w;
    level.height = h;
    level.stride = w + 1;
    level.texels.resize(static_cast<size_t>(level.stride) * (h + 1));
    uint32_t* texels = level.texels.data();
    for (int y = 0; y < h; ++y) {
      const float* src = current + static_cast<size_t>(y) * w * 3;
      uint32_t* row = texels + static_cast<size_t>(y) * level.stride;
      for (int x = 0; x < w; ++x) {
        row[x] = static_cast<uint32_t>(ToByte(src[3 * x])) |
                 (static_cast<uint32_t>(ToByte(src[3 * x + 1])) << 8) |
                 (static_cast<uint32_t>(ToByte(src[3 * x + 2])) << 16);
      }
      row[w] = row[0];  // the padding column repeats column 0
    }
    // The padding row repeats row 0.
    std::copy(texels, texels + level.stride,
              texels + static_cast<size_t>(h) * level.stride);
    levels_.push_back(std::move(level));
    if (w == 1 && h == 1) break;
    // 2x2 box filter in float (a side of 1 stays 1): the taps summed from 0
    // in row-major order, divided by their count.
    const int nw = std::max(1, w / 2);
    const int nh = std::max(1, h / 2);
    std::unique_ptr<float[]> next(new float[static_cast<size_t>(nw) * nh * 3]);
    const int taps_x = w > 1 ? 2 : 1;
    const int taps_y = h > 1 ? 2 : 1;
    for (int y = 0; y < nh; ++y) {
      float* dst = next.get() + static_cast<size_t>(y) * nw * 3;
      const float* src0 = current + static_cast<size_t>(taps_y * y) * w * 3;
      if (taps_x == 2 && taps_y == 2) {
        const float* src1 = src0 + static_cast<size_t>(w) * 3;
        for (int x = 0; x < nw; ++x) {
          for (int c = 0; c < 3; ++c) {
            float sum = 0.0f;
            sum += src0[6 * x + c];
            sum += src0[6 * x + 3 + c];
            sum += src1[6 * x + c];
            sum += src1[6 * x + 3 + c];
            dst[3 * x + c] = sum / 4;
          }
        }
        continue;
      }
      for (int x = 0; x < nw; ++x) {
        for (int c = 0; c < 3; ++c) {
          float sum = 0.0f;
          for (int dy = 0; dy < taps_y; ++dy) {
            for (int dx = 0; dx < taps_x; ++dx) {
              sum +=
                  src0[(static_cast<size_t>(dy) * w + taps_x * x + dx) * 3 + c];
            }
          }
          dst[3 * x + c] = sum / (taps_x * taps_y);
        }
      }
    }
    storage = std::move(next);
    current = storage.get();
    w = nw;
    h = nh;
  }
  IndexLevels();
}

void Texture::IndexLevels() {
  level_table_.clear();
  for (const Level& level : levels_) {
    level_table_.push_back(
        {level.texels.data(), level.width - 1, level.height - 1, level.stride});
  }
  level_table_data_ = level_table_.data();
  last_level_ = num_levels() - 1;
}

// Filtering arithmetic on RGB values: channel c in lane c of an F4 (the
// fourth lane carries the unused alpha), per channel the same float
// operations as Eigen::Vector3f would do.
struct Texture::Rgb {
  simd::F4 v;
  static Rgb Zero() { return {simd::F4::Set1(0.0f)}; }
  Rgb operator+(const Rgb& o) const { return {v + o.v}; }
  Rgb operator-(const Rgb& o) const { return {v - o.v}; }
  friend Rgb operator*(float a, const Rgb& x) {
    return {simd::F4::Set1(a) * x.v};
  }
  Eigen::Vector3f ToVector() const {
    float lanes[4];
    Store(lanes, v);
    return Eigen::Vector3f(lanes[0], lanes[1], lanes[2]);
  }
};

inline Texture::Rgb Texture::Bilinear(const Level& level, float s,
                                      float t) const {
  const float x = BoundTexelCoordinate(s - 0.5f);
  const float y = BoundTexelCoordinate(t - 0.5f);
  const int ix = FloorToInt(x);
  const int iy = FloorToInt(y);
  const float ax = x - static_cast<float>(ix);
  const float ay = y - static_cast<float>(iy);
  // Wrap with a power-of-two mask (two's complement makes negative indices
  // wrap).
  const int wm = level.width - 1;
  const int hm = level.height - 1;
  const int x0 = ix & wm;
  const int y0 = iy & hm;
  const int x1 = x0 + 1;  // the padding column repeats column 0
  const uint32_t* row0 =
      level.texels.data() + static_cast<size_t>(y0) * level.stride;
  const uint32_t* row1 = row0 + level.stride;
  const float w00 = (1 - ax) * (1 - ay), w10 = ax * (1 - ay);
  const float w01 = (1 - ax) * ay, w11 = ax * ay;
  simd::F4 t00, t10, t01, t11;
  simd::UnpackTexels(row0[x0], row0[x1], &t00, &t10);
  simd::UnpackTexels(row1[x0], row1[x1], &t01, &t11);
  const auto weight = [](float w) {
    return simd::F4::Set1(w * (1.0f / 255.0f));
  };
  simd::F4 sum = t00 * weight(w00);
  sum = sum + t10 * weight(w10);
  sum = sum + t01 * weight(w01);
  sum = sum + t11 * weight(w11);
  return {sum};
}

inline Texture::Rgb Texture::LookupRgb(float s, float t, float lod) const {
  const int last = num_levels() - 1;
  if (!(lod > 0.0f)) return Bilinear(levels_[0], s, t);  // also NaN
  if (lod >= static_cast<float>(last)) {
    const float scale = 1.0f / static_cast<float>(1 << last);
    return Bilinear(levels_[last], s * scale, t * scale);
  }
  int l0 = static_cast<int>(lod);
  // "Brilinear": levels are blended only in the middle half of each octave
  // (GPUs' cheap trilinear); near a level one bilinear lookup does. Continuous
  // in lod.
  const float a =
      std::clamp(2.0f * (lod - static_cast<float>(l0)) - 0.5f, 0.0f, 1.0f);
  if (a >= 1.0f) ++l0;
  const float scale0 = 1.0f / static_cast<float>(1 << l0);
  const Rgb c0 = Bilinear(levels_[l0], s * scale0, t * scale0);
  if (a <= 0.0f || a >= 1.0f) return c0;
  const Rgb c1 =
      Bilinear(levels_[l0 + 1], s * scale0 * 0.5f, t * scale0 * 0.5f);
  return c0 + a * (c1 - c0);
}

Eigen::Vector3f Texture::Lookup(float s, float t, float lod) const {
  return LookupRgb(s, t, lod).ToVector();
}

Eigen::Vector3f Texture::Sample(float s, float t, float dsdx, float dtdx,
                                float dsdy, float dtdy, int max_taps) const {
  const float lx2 = dsdx * dsdx + dtdx * dtdx;
  const float ly2 = dsdy * dsdy + dtdy * dtdy;
  float major_s = dsdx, major_t = dtdx;
  float major2 = lx2, minor2 = ly2;
  if (ly2 > lx2) {
    major_s = dsdy;
    major_t = dtdy;
    major2 = ly2;
    minor2 = lx2;
  }
  const float major = std::sqrt(major2);
  float minor = std::sqrt(minor2);
  int taps = 1;
  if (max_taps > 1 && major > 1.0f && major > 1.5f * minor) {
    // ceil(major / minor), bounded first so that a footprint with a zero
    // minor axis converts to int safely (it gets the most taps).
    const float ratio = -major / std::max(minor, 1e-6f);
    taps = std::min(max_taps, -FloorToInt(ratio < -16.0f ? -16.0f : ratio));
    minor = std::max(minor, major / static_cast<float>(taps));
  } else {
    minor = major;  // isotropic: the larger axis decides the level
  }
  const float lod = minor > 1.0f ? FastLog2(minor) : 0.0f;
  if (taps == 1) return LookupRgb(s, t, lod).ToVector();
  Rgb sum = Rgb::Zero();
  const float inv_taps = 1.0f / static_cast<float>(taps);
  for (int k = 0; k < taps; ++k) {
    const float a = (static_cast<float>(k) + 0.5f) * inv_taps - 0.5f;
    sum = sum + LookupRgb(s + a * major_s, t + a * major_t, lod);
  }
  return (inv_taps * sum).ToVector();
}

void Texture::SampleQuad(const Quad& quad, int max_taps, QuadRgb* out) {
#if defined(__SSE2__)
  const Quad* const quads[1] = {&quad};
  QuadRgb* const outs[1] = {out};
  SampleLanes<simd::F4>(quads, max_taps, outs);
#else
  // Without SSE2 (no int lanes) each lookup is Sample() itself.
  for (int j = 0; j < 4; ++j) {
    const Eigen::Vector3f c = quad.texture[j]->Sample(
        quad.s[j], quad.t[j], quad.dsdx[j], quad.dtdx[j], quad.dsdy[j],
        quad.dtdy[j], max_taps);
    out->r[j] = c[0];
    out->g[j] = c[1];
    out->b[j] = c[2];
  }
#endif
}

void Texture::SampleQuads(const Quad* quads, int n, int max_taps,
                          QuadRgb* out) {
  int i = 0;
#if defined(REGNET_HAVE_AVX2_PATHS)
  if (UseAvx2()) {
    for (; i + 2 <= n; i += 2) {
      SampleQuadPairAvx2(quads[i], quads[i + 1], max_taps, &out[i],
                         &out[i + 1]);
    }
  }
#endif
  for (; i < n; ++i) SampleQuad(quads[i], max_taps, &out[i]);
}

void Texture::SampleBatch(const Request* requests, int n, int max_taps,
                          Eigen::Vector3f* out) {
  constexpr int kQuads = 16;
  Quad quads[kQuads];
  QuadRgb rgb[kQuads];
  for (int base = 0; base < n; base += 4 * kQuads) {
    const int count = std::min(4 * kQuads, n - base);
    const int num_quads = (count + 3) / 4;
    // A short last quad repeats its last request in the spare lanes.
    for (int k = 0; k < 4 * num_quads; ++k) {
      const Request& r = requests[base + std::min(k, count - 1)];
      Quad& quad = quads[k / 4];
      const int j = k % 4;
      quad.texture[j] = r.texture;
      quad.s[j] = r.s;
      quad.t[j] = r.t;
      quad.dsdx[j] = r.dsdx;
      quad.dtdx[j] = r.dtdx;
      quad.dsdy[j] = r.dsdy;
      quad.dtdy[j] = r.dtdy;
    }
    SampleQuads(quads, num_quads, max_taps, rgb);
    for (int k = 0; k < count; ++k) {
      const QuadRgb& c = rgb[k / 4];
      out[base + k] = Eigen::Vector3f(c.r[k % 4], c.g[k % 4], c.b[k % 4]);
    }
  }
}

ImageF Texture::LevelImage(int level) const {
  REGNET_CHECK(level >= 0 && level < num_levels())
      << "texture level " << level << " out of range [0, " << num_levels()
      << ")";
  const Level& l = levels_[level];
  ImageF out(l.width, l.height, 3);
  for (int y = 0; y < l.height; ++y) {
    for (int x = 0; x < l.width; ++x) {
      const uint32_t texel = l.texels[static_cast<size_t>(y) * l.stride + x];
      for (int c = 0; c < 3; ++c) {
        out.at(x, y, c) = ((texel >> (8 * c)) & 255) / 255.0f;
      }
    }
  }
  return out;
}

// ---------------------------------------------------------------------------
// Procedural patterns

namespace {

// Integer lattice hash -> [0, 1).
inline float Hash01(uint32_t x, uint32_t y, uint32_t seed) {
  uint32_t h = x * 0x8DA6B343u ^ y * 0xD8163841u ^ seed * 0xCB1AB31Fu;
  h ^= h >> 16;
  h *= 0x7FEB352Du;
  h ^= h >> 15;
  h *= 0x846CA68Bu;
  h ^= h >> 16;
  return static_cast<float>(h >> 8) * (1.0f / 16777216.0f);
}

inline float Fade(float t) { return t * t * t * (t * (t * 6 - 15) + 10); }

// i mod period in [0, period). Noise periods are powers of two (the base period
// and its doublings), so a mask gives the same result as % without a division.
inline int Wrap(int i, int period) {
  if ((period & (period - 1)) == 0) return i & (period - 1);
  const int m = i % period;
  return m < 0 ? m + period : m;
}

// What the noise functions need of one coordinate u in [0, period): its
// lattice cell's two (wrapped) corner indices, the offset into the cell and
// the offset's fade. Noise is only evaluated at texel centres, so these are
// computed once per column (and row) rather than per texel.
struct NoiseAxis {
  int i0, i1;
  float d;     // u - floor(u)
  float d1;    // d - 1
  float fade;  // Fade(d)
};

NoiseAxis MakeNoiseAxis(float u, int period) {
  const float fu = static_cast<float>(FloorToInt(u));
  NoiseAxis a;
  a.i0 = Wrap(static_cast<int>(fu), period);
  a.i1 = Wrap(a.i0 + 1, period);
  a.d = u - fu;
  a.d1 = a.d - 1;
  a.fade = Fade(a.d);
  return a;
}

// Value noise of period `period` lattice cells at (u, v): in [0, 1].
// `lattice[j * period + i]` = Hash01(i, j, seed) of the octave's seed.
inline float ValueNoise(const NoiseAxis& u, const NoiseAxis& v, int period,
                        const float* lattice) {
  const float* row0 = lattice + v.i0 * period;
  const float* row1 = lattice + v.i1 * period;
  const float n00 = row0[u.i0], n10 = row0[u.i1];
  const float n01 = row1[u.i0], n11 = row1[u.i1];
  const float top = n00 + u.fade * (n10 - n00);
  const float bottom = n01 + u.fade * (n11 - n01);
  return top + v.fade * (bottom - top);
}

// Gradient noise of period `period`: roughly in [-0.7, 0.7]. `lattice` holds
// (cos, sin) of each lattice point's gradient angle, 2 floats per point.
inline float GradientNoise(const NoiseAxis& u, const NoiseAxis& v, int period,
                           const float* lattice) {
  const float* row0 = lattice + 2 * (v.i0 * period);
  const float* row1 = lattice + 2 * (v.i1 * period);
  const auto grad = [](const float* g, float x, float y) {
    return g[0] * x + g[1] * y;
  };
  const float n00 = grad(row0 + 2 * u.i0, u.d, v.d);
  const float n10 = grad(row0 + 2 * u.i1, u.d1, v.d);
  const float n01 = grad(row1 + 2 * u.i0, u.d, v.d1);
  const float n11 = grad(row1 + 2 * u.i1, u.d1, v.d1);
  const float top = n00 + u.fade * (n10 - n00);
  const float bottom = n01 + u.fade * (n11 - n01);
  return top + v.fade * (bottom - top);
}

struct Fractal {
  int base_period = 4;  // lattice cells across the tile at the first octave
  int octaves = 4;
  float persistence = 0.5f;
  uint32_t seed = 0;
  // Per-octave lattice tables of ValueNoise / GradientNoise, made on first
  // use: the hashes and gradient angles of a lattice point are computed once
  // per texture rather than for every texel that touches it.
  mutable int table_kind = -1;  // 0 value, 1 gradient
  mutable std::vector<std::vector<float>> tables;
};

Fractal RandomFractal(SynthRandom& rng, int size, int min_log2, int max_log2) {
  Fractal f;
  f.base_period = 1 << rng.UniformInt(min_log2, max_log2);
  const int max_octaves =
      std::max(1, static_cast<int>(std::log2(size / 2.0 / f.base_period)) + 1);
  f.octaves = std::min(max_octaves, rng.UniformInt(2, 6));
  f.persistence = static_cast<float>(rng.Uniform(0.35, 0.7));
  f.seed = static_cast<uint32_t>(rng.Next());
  return f;
}

void BuildLatticeTables(const Fractal& f, int table_kind) {
  f.tables.assign(f.octaves, {});
  int period = f.base_period;
  for (int o = 0; o < f.octaves; ++o) {
    const uint32_t s = f.seed + 7919u * static_cast<uint32_t>(o);
    std::vector<float>& table = f.tables[o];
    table.resize(static_cast<size_t>(period) * period * (table_kind + 1));
    for (int j = 0; j < period; ++j) {
      for (int i = 0; i < period; ++i) {
        const size_t k = static_cast<size_t>(j) * period + i;
        if (table_kind == 0) {
          table[k] = Hash01(i, j, s);
        } else {
          const float angle = Hash01(i, j, s) * 6.2831853f;
          table[2 * k] = std::cos(angle);
          table[2 * k + 1] = std::sin(angle);
        }
      }
    }
    period *= 2;
  }
  f.table_kind = table_kind;
}

// The fractal at every texel centre ((x + 0.5) / n, (y + 0.5) / n) of an
// n x n tile, texel (x, y) at y * n + x: per texel the sum over octaves of
// amplitude times noise (at tile coordinates times the octave's period),
// divided by the sum of the amplitudes. kind 0 = value, 1 = gradient, 2 =
// turbulence.
std::vector<float> FractalField(const Fractal& f, int n, int kind) {
  std::vector<float> out(static_cast<size_t>(n) * n);
  const int table_kind = kind == 0 ? 0 : 1;
  if (f.table_kind != table_kind) BuildLatticeTables(f, table_kind);
  const float inv = 1.0f / static_cast<float>(n);
  // Columns and rows share the coordinates, so one table per octave serves
  // both axes.
  std::vector<NoiseAxis> axes(static_cast<size_t>(f.octaves) * n);
  std::vector<float> amplitudes(f.octaves);
  float norm = 0.0f, amplitude = 1.0f;
  int period = f.base_period;
  for (int o = 0; o < f.octaves; ++o) {
    for (int x = 0; x < n; ++x) {
      const float u = (x + 0.5f) * inv;
      axes[static_cast<size_t>(o) * n + x] = MakeNoiseAxis(u * period, period);
    }
    amplitudes[o] = amplitude;
    norm += amplitude;
    amplitude *= f.persistence;
    period *= 2;
  }
  std::vector<float> sum(n);
  for (int y = 0; y < n; ++y) {
    std::fill(sum.begin(), sum.end(), 0.0f);
    period = f.base_period;
    for (int o = 0; o < f.octaves; ++o) {
      const float* lattice = f.tables[o].data();
      const NoiseAxis* columns = axes.data() + static_cast<size_t>(o) * n;
      const NoiseAxis row = columns[y];
      const float a = amplitudes[o];
      if (kind == 0) {
        for (int x = 0; x < n; ++x) {
          sum[x] += a * ValueNoise(columns[x], row, period, lattice);
        }
      } else if (kind == 1) {
        for (int x = 0; x < n; ++x) {
          sum[x] += a * GradientNoise(columns[x], row, period, lattice);
        }
      } else {
        for (int x = 0; x < n; ++x) {
          sum[x] +=
              a * std::fabs(GradientNoise(columns[x], row, period, lattice));
        }
      }
      period *= 2;
    }
    float* dst = out.data() + static_cast<size_t>(y) * n;
    for (int x = 0; x < n; ++x) dst[x] = sum[x] / norm;
  }
  return out;
}

Eigen::Vector3f RandomColor(SynthRandom& rng) {
  // HSV with a wide range of saturation and value.
  const float h = static_cast<float>(rng.Uniform(0.0, 6.0));
  const float s = static_cast<float>(rng.Uniform(0.1, 1.0));
  const float v = static_cast<float>(rng.Uniform(0.15, 1.0));
  const int i = static_cast<int>(h) % 6;
  const float f = h - std::floor(h);
  const float p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  switch (i) {
    case 0:
      return {v, t, p};
    case 1:
      return {q, v, p};
    case 2:
      return {p, v, t};
    case 3:
      return {p, q, v};
    case 4:
      return {t, p, v};
    default:
      return {v, p, q};
  }
}

// A piecewise-linear colour map through 2-4 random colours.
struct Palette {
  std::vector<Eigen::Vector3f> colors;
  Eigen::Vector3f At(float v) const {
    v = std::clamp(v, 0.0f, 1.0f) * static_cast<float>(colors.size() - 1);
    const int i =
        std::min(static_cast<int>(v), static_cast<int>(colors.size()) - 2);
    const float a = v - static_cast<float>(i);
    return colors[i] + a * (colors[i + 1] - colors[i]);
  }
};

Palette RandomPalette(SynthRandom& rng, int min_colors = 2,
                      int max_colors = 4) {
  Palette p;
  const int n = rng.UniformInt(min_colors, max_colors);
  for (int i = 0; i < n; ++i) p.colors.push_back(RandomColor(rng));
  // Ensure contrast between the ends, or the texture is nearly flat.
  if ((p.colors.front() - p.colors.back()).norm() < 0.3f) {
    p.colors.back() = Eigen::Vector3f::Ones() - p.colors.front();
  }
  return p;
}

// Rescales a scalar field to [0, 1] by its range.
void Normalize(std::vector<float>& field) {
  const auto [lo, hi] = std::minmax_element(field.begin(), field.end());
  const float a = *lo, range = std::max(*hi - *lo, 1e-6f);
  for (float& v : field) v = (v - a) / range;
}

float Smoothstep(float e0, float e1, float x) {
  const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}

}  // namespace

void ProceduralTextureOptions::Check() const {
  REGNET_CHECK(IsPowerOfTwo(size) && size >= 8 && size <= 16384)
      << "procedural texture size must be a power of two in [8, 16384], got "
      << size;
  REGNET_CHECK(detail_amplitude >= 0.0 && detail_amplitude <= 1.0)
      << "texture detail amplitude must be in [0, 1], got " << detail_amplitude;
}

ImageF MakeProceduralTexture(uint64_t seed,
                             const ProceduralTextureOptions& options) {
  SynthRandom rng(SynthRandom::Mix(seed, 0x7E47));
  const auto pattern = static_cast<ProceduralPattern>(
      rng.UniformInt(0, static_cast<int>(ProceduralPattern::kNumPatterns) - 1));
  return MakeProceduralTexture(seed, pattern, options);
}

ImageF MakeProceduralTexture(uint64_t seed, ProceduralPattern pattern,
                             const ProceduralTextureOptions& options) {
  options.Check();
  const int n = options.size;
  const float inv = 1.0f / static_cast<float>(n);
  SynthRandom rng(SynthRandom::Mix(seed, 0x7E48));
  ImageF out(n, n, 3);
  std::vector<float> field(static_cast<size_t>(n) * n);
  auto for_each = [&](auto&& fn) {
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) fn(x, y, (x + 0.5f) * inv, (y + 0.5f) * inv);
    }
  };
  auto write_palette = [&](const Palette& palette, float gamma) {
    Normalize(field);
    for (size_t i = 0; i < field.size(); ++i) {
      const Eigen::Vector3f c = palette.At(std::pow(field[i], gamma));
      for (int k = 0; k < 3; ++k) out.data()[3 * i + k] = c[k];
    }
  };
  const float gamma = static_cast<float>(std::exp(rng.Uniform(-0.5, 0.5)));

  switch (pattern) {
    case ProceduralPattern::kValueNoise:
    case ProceduralPattern::kGradientNoise:
    case ProceduralPattern::kTurbulence: {
      const int kind = pattern == ProceduralPattern::kValueNoise      ? 0
                       : pattern == ProceduralPattern::kGradientNoise ? 1
                                                                      : 2;
      const Fractal f = RandomFractal(rng, n, 1, 4);
      field = FractalField(f, n, kind);
      write_palette(RandomPalette(rng), gamma);
      break;
    }
    case ProceduralPattern::kStripes: {
      int kx = 0, ky = 0;
      while (kx == 0 && ky == 0) {
        kx = rng.UniformInt(-12, 12);
        ky = rng.UniformInt(0, 12);
      }
      const Fractal warp = RandomFractal(rng, n, 1, 3);
      const float warp_amount = static_cast<float>(rng.Uniform(0.0, 1.5));
      const float sharpness = static_cast<float>(rng.Uniform(0.0, 0.45));
      const std::vector<float> warp_field = FractalField(warp, n, 1);
      for_each([&](int x, int y, float u, float v) {
        const float phase =
            6.2831853f *
            (kx * u + ky * v +
             warp_amount * warp_field[static_cast<size_t>(y) * n + x]);
        const float s = 0.5f + 0.5f * std::sin(phase);
        field[static_cast<size_t>(y) * n + x] =
            Smoothstep(sharpness, 1 - sharpness, s);
      });
      write_palette(RandomPalette(rng, 2, 3), 1.0f);
      break;
    }
    case ProceduralPattern::kCheckers: {
      const int cx = 1 << rng.UniformInt(1, 4);
      const int cy = rng.Bernoulli(0.7) ? cx : 1 << rng.UniformInt(1, 4);
      const bool per_cell = rng.Bernoulli(0.5);
      const Palette palette = RandomPalette(rng, 2, 4);
      const Fractal mod = RandomFractal(rng, n, 2, 4);
      const float mod_amount = static_cast<float>(rng.Uniform(0.0, 0.4));
      const uint32_t cell_seed = static_cast<uint32_t>(rng.Next());
      const std::vector<float> mod_field = FractalField(mod, n, 0);
      for_each([&](int x, int y, float u, float v) {
        const int i = static_cast<int>(u * cx), j = static_cast<int>(v * cy);
        const float base =
            per_cell ? Hash01(i, j, cell_seed) : ((i + j) & 1 ? 1.0f : 0.0f);
        const Eigen::Vector3f c =
            palette.At(base) *
            (1.0f +
             mod_amount * (mod_field[static_cast<size_t>(y) * n + x] - 0.5f));
        for (int k = 0; k < 3; ++k) out.at(x, y, k) = c[k];
      });
      break;
    }
    case ProceduralPattern::kBricks: {
      const int rows = 1 << rng.UniformInt(2, 4);
      const int cols = std::max(1, rows / (1 << rng.UniformInt(0, 2)));
      const float mortar = static_cast<float>(rng.Uniform(0.03, 0.12));
      const Eigen::Vector3f brick = RandomColor(rng);
      const Eigen::Vector3f mortar_color = RandomColor(rng);
      const float jitter = static_cast<float>(rng.Uniform(0.05, 0.4));
      const uint32_t cell_seed = static_cast<uint32_t>(rng.Next());
      const Fractal grain = RandomFractal(rng, n, 3, 5);
      const std::vector<float> grain_field = FractalField(grain, n, 0);
      for_each([&](int x, int y, float u, float v) {
        const float row = v * rows;
        const int j = static_cast<int>(row);
        const float col = u * cols + ((j & 1) ? 0.5f : 0.0f);
        const int i = Wrap(static_cast<int>(std::floor(col)), cols);
        const float fu = col - std::floor(col),
                    fv = row - static_cast<float>(j);
        const float edge =
            std::min(std::min(fu, 1 - fu) * rows / cols, std::min(fv, 1 - fv));
        const float m = Smoothstep(mortar * 0.5f, mortar, edge);
        const float g = grain_field[static_cast<size_t>(y) * n + x];
        const Eigen::Vector3f b =
            brick * (1.0f + jitter * (Hash01(i, j, cell_seed) - 0.5f) * 2.0f) *
            (0.8f + 0.4f * g);
        const Eigen::Vector3f c =
            mortar_color * (0.9f + 0.2f * g) + m * (b - mortar_color);
        for (int k = 0; k < 3; ++k) out.at(x, y, k) = c[k];
      });
      break;
    }
    case ProceduralPattern::kColorField: {
      Fractal f[3];
      for (auto& fi : f) fi = RandomFractal(rng, n, 0, 2);
      std::vector<float> channels[3];
      for (int k = 0; k < 3; ++k) {
        channels[k] = FractalField(f[k], n, 1);
        Normalize(channels[k]);
      }
      // A random colour basis: each field pulls towards its own colour.
      const Eigen::Vector3f base = RandomColor(rng) * 0.5f;
      const Eigen::Vector3f axes[3] = {RandomColor(rng), RandomColor(rng),
                                       RandomColor(rng)};
      for (size_t i = 0; i < field.size(); ++i) {
        Eigen::Vector3f c = base;
        for (int k = 0; k < 3; ++k) c += (channels[k][i] - 0.5f) * axes[k];
        for (int k = 0; k < 3; ++k) out.data()[3 * i + k] = c[k];
      }
      break;
    }
    case ProceduralPattern::kSpots:
    default: {
      const Fractal f = RandomFractal(rng, n, 1, 3);
      field = FractalField(f, n, 0);
      write_palette(RandomPalette(rng, 2, 3), gamma);
      const int spots = rng.UniformInt(8, 60);
      for (int s = 0; s < spots; ++s) {
        const float sx = static_cast<float>(rng.Uniform()),
                    sy = static_cast<float>(rng.Uniform());
        const float r = static_cast<float>(rng.Uniform(0.01, 0.12));
        const Eigen::Vector3f c = RandomColor(rng);
        const int x0 = static_cast<int>(std::floor((sx - r) * n)) - 1;
        const int x1 = static_cast<int>(std::ceil((sx + r) * n)) + 1;
        const int y0 = static_cast<int>(std::floor((sy - r) * n)) - 1;
        const int y1 = static_cast<int>(std::ceil((sy + r) * n)) + 1;
        for (int y = y0; y <= y1; ++y) {
          for (int x = x0; x <= x1; ++x) {
            const float du = (x + 0.5f) * inv - sx, dv = (y + 0.5f) * inv - sy;
            const float d = std::sqrt(du * du + dv * dv);
            // Anti-aliased disc edge one texel wide.
            const float a = std::clamp((r - d) * n + 0.5f, 0.0f, 1.0f);
            if (a <= 0.0f) continue;
            const int wx = Wrap(x, n), wy = Wrap(y, n);
            for (int k = 0; k < 3; ++k) {
              float& o = out.at(wx, wy, k);
              o += a * (c[k] - o);
            }
          }
        }
      }
      break;
    }
  }

  // Fine detail over everything, at a random high frequency.
  const float amount =
      static_cast<float>(options.detail_amplitude * rng.Uniform(0.5, 1.5));
  if (amount > 0.0f) {
    Fractal detail;
    // At least one lattice cell: a tile of 8 texels would otherwise get
    // 8 / 16 = 0 (sizes from 16 up are unchanged).
    detail.base_period = std::max(1, n / (1 << rng.UniformInt(2, 4)));
    detail.octaves = 2;
    detail.persistence = 0.5f;
    detail.seed = static_cast<uint32_t>(rng.Next());
    const std::vector<float> detail_field = FractalField(detail, n, 0);
    for_each([&](int x, int y, float u, float v) {
      const float d =
          1.0f +
          amount * 2.0f * (detail_field[static_cast<size_t>(y) * n + x] - 0.5f);
      for (int k = 0; k < 3; ++k) out.at(x, y, k) *= d;
    });
  }
  for (float& v : out.vector()) v = std::clamp(v, 0.0f, 1.0f);
  return out;
}

// ---------------------------------------------------------------------------
// Image textures

std::vector<ImageRgb8> LoadTextureImages(const std::string& dir) {
  namespace fs = std::filesystem;
  REGNET_CHECK(IsDir(dir)) << "--textures: '" << dir << "' is not a directory";
  std::error_code ec;
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) {
      return static_cast<char>(std::tolower(c));
    });
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" ||
        ext == ".tif" || ext == ".tiff" || ext == ".webp" || ext == ".ppm") {
      files.push_back(entry.path().string());
    }
  }
  REGNET_CHECK(!ec) << "--textures: cannot list '" << dir
                    << "': " << ec.message();
  std::sort(files.begin(), files.end());
  REGNET_CHECK(!files.empty())
      << "--textures: no image files (png, jpg, bmp, tif, webp, ppm) in '"
      << dir << "'";
  std::vector<ImageRgb8> images;
  for (const auto& file : files) {
    const cv::Mat bgr = cv::imread(file, cv::IMREAD_COLOR);
    REGNET_CHECK(!bgr.empty())
        << "--textures: cannot decode image '" << file << "'";
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    ImageRgb8 image(rgb.cols, rgb.rows, 3);
    for (int y = 0; y < rgb.rows; ++y) {
      std::copy(rgb.ptr<uint8_t>(y), rgb.ptr<uint8_t>(y) + 3 * rgb.cols,
                image.data() + static_cast<size_t>(y) * rgb.cols * 3);
    }
    images.push_back(std::move(image));
  }
  return images;
}

ImageF TextureFromImage(const ImageRgb8& image, int size) {
  REGNET_CHECK(image.channels() == 3 && !image.empty())
      << "texture image must be a non-empty RGB image";
  REGNET_CHECK(IsPowerOfTwo(size))
      << "texture size must be a power of two, got " << size;
  const cv::Mat src(image.height(), image.width(), CV_8UC3,
                    const_cast<uint8_t*>(image.data()));
  cv::Mat resized;
  cv::resize(src, resized, cv::Size(size, size), 0, 0, cv::INTER_AREA);
  ImageF out(2 * size, 2 * size, 3);
  for (int y = 0; y < 2 * size; ++y) {
    const int sy = y < size ? y : 2 * size - 1 - y;
    const uint8_t* row = resized.ptr<uint8_t>(sy);
    for (int x = 0; x < 2 * size; ++x) {
      const int sx = x < size ? x : 2 * size - 1 - x;
      for (int c = 0; c < 3; ++c) out.at(x, y, c) = row[3 * sx + c] / 255.0f;
    }
  }
  return out;
}

// ---------------------------------------------------------------------------
// TextureBank

void TextureBankOptions::Check() const {
  REGNET_CHECK(num_procedural >= 0)
      << "number of procedural textures must be >= 0";
  procedural.Check();
  REGNET_CHECK(IsPowerOfTwo(image_size) && image_size <= 8192)
      << "image texture size must be a power of two <= 8192, got "
      << image_size;
}

TextureBank::TextureBank(uint64_t seed, const TextureBankOptions& options)
    : seed_(seed), options_(options) {
  options_.Check();
  if (!options_.image_dir.empty())
    images_ = LoadTextureImages(options_.image_dir);
  REGNET_CHECK(options_.num_procedural + images_.size() > 0)
      << "texture bank is empty: no procedural textures and no images";
  for (size_t i = 0; i < options_.num_procedural + images_.size(); ++i) {
    slots_.push_back(std::make_unique<Slot>());
  }
}

int TextureBank::TextureWidth(int index) const {
  REGNET_CHECK(index >= 0 && index < size())
      << "texture index " << index << " out of range [0, " << size() << ")";
  return index < options_.num_procedural ? options_.procedural.size
                                         : 2 * options_.image_size;
}

const Texture& TextureBank::Get(int index) const {
  REGNET_CHECK(index >= 0 && index < size())
      << "texture index " << index << " out of range [0, " << size() << ")";
  Slot& slot = *slots_[index];
  std::call_once(slot.once, [&]() {
    if (index < options_.num_procedural) {
      slot.texture = Texture(MakeProceduralTexture(
          SynthRandom::Mix(seed_, index), options_.procedural));
    } else {
      slot.texture = Texture(TextureFromImage(
          images_[index - options_.num_procedural], options_.image_size));
    }
  });
  return slot.texture;
}

}  // namespace regnet
