#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/geometry/image.h"

namespace regnet {

// The deterministic random source of the synthetic generator (textures, scenes,
// photometry). SplitMix64 with uniform and normal variates computed here rather
// than by <random>'s distributions, whose output differs between standard
// libraries: a seed gives the same data on every machine and at every thread
// count.
class SynthRandom {
 public:
  explicit SynthRandom(uint64_t seed) : state_(seed) {}

  // A well-mixed seed for sub-stream `index` of `seed` (pair i of a run,
  // texture k of a bank): streams of different indices are unrelated.
  static uint64_t Mix(uint64_t seed, uint64_t index);

  uint64_t Next();
  // Uniform in [0, 1).
  double Uniform();
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [lo, hi] (inclusive).
  int UniformInt(int lo, int hi);
  // Standard normal (Box-Muller).
  double Normal();
  bool Bernoulli(double p) { return Uniform() < p; }
  // Uniform on the unit sphere.
  Eigen::Vector3d UnitVector();

 private:
  uint64_t state_;
};

// A tileable RGB texture with a mip pyramid, sampled with wrap-around
// addressing. Texture coordinates (s, t) are in texels of the finest level;
// texel (i, j) has its centre at (i + 0.5, j + 0.5), as for images.
class Texture {
 public:
  Texture() = default;
  // `rgb`: 3 channels in [0, 1], width and height powers of two in [1, 16384]
  // (SampleQuad forms row offsets with 16-bit multiplies).
  explicit Texture(const ImageF& rgb);
  // Move-only: the level table points into the texel storage.
  Texture(const Texture&) = delete;
  Texture& operator=(const Texture&) = delete;
  Texture(Texture&&) = default;
  Texture& operator=(Texture&&) = default;

  // Texel coordinates are bounded to +-this before they become indices.
  static constexpr float kMaxTexelCoordinate = 1073741824.0f;  // 2^30

  int width() const { return levels_.empty() ? 0 : levels_[0].width; }
  int height() const { return levels_.empty() ? 0 : levels_[0].height; }
  int num_levels() const { return static_cast<int>(levels_.size()); }

  // Trilinear lookup at level of detail `lod` (0 = finest; a fraction blends
  // two levels in the middle half of each octave, one level does near
  // integers).
  Eigen::Vector3f Lookup(float s, float t, float lod) const;

  // Anti-aliased lookup for a pixel whose footprint in texture space is spanned
  // by the derivatives (ds/dx, dt/dx) and (ds/dy, dt/dy) (texels per pixel):
  // the mip level follows the minor axis and up to `max_taps` trilinear taps
  // are spread along the major axis (anisotropic filtering, as GPUs do), so
  // grazing surfaces neither alias nor blur away.
  Eigen::Vector3f Sample(float s, float t, float dsdx, float dtdx, float dsdy,
                         float dtdy, int max_taps = 4) const;

  // Level `level` as an RGB float image (for tests and figures).
  ImageF LevelImage(int level) const;

  // One Sample() call: the texture and its arguments.
  struct Request {
    const Texture* texture = nullptr;
    float s = 0.0f, t = 0.0f;
    float dsdx = 0.0f, dtdx = 0.0f, dsdy = 0.0f, dtdy = 0.0f;
  };
  // out[i] = requests[i].texture->Sample(..., max_taps) for i < n, bit for
  // bit. With SSE2, four requests go through the filter at once, one per SIMD
  // lane; each lane keeps its own texture, mip level and tap count, and does
  // exactly the float operations of Sample().
  static void SampleBatch(const Request* requests, int n, int max_taps,
                          Eigen::Vector3f* out);

  // Four Sample() calls in structure-of-arrays form, one per SIMD lane.
  struct Quad {
    const Texture* texture[4] = {nullptr, nullptr, nullptr, nullptr};
    alignas(16) float s[4];
    alignas(16) float t[4];
    alignas(16) float dsdx[4];
    alignas(16) float dtdx[4];
    alignas(16) float dsdy[4];
    alignas(16) float dtdy[4];
  };
  // Planar RGB of four lookups.
  struct QuadRgb {
    alignas(16) float r[4];
    alignas(16) float g[4];
    alignas(16) float b[4];
  };
  // The four lookups of `quad` (every texture set), bit for bit as Sample().
  static void SampleQuad(const Quad& quad, int max_taps, QuadRgb* out);
  // SampleQuad() of quads[i] into out[i] for i < n. Where the CPU has AVX2
  // (checked at run time; REGNET_DISABLE_AVX2=1 in the environment turns it
  // off), two quads share one pass through eight lanes, which does per lane
  // the same float operations: the results are the same bits either way.
  static void SampleQuads(const Quad* quads, int n, int max_taps, QuadRgb* out);

 private:
  struct Level {
    int width = 0;
    int height = 0;
    // Row length of `texels`: width + 1.
    int stride = 1;
    // RGBA8 texels (A unused), texel (x, y) at y * stride + x, with column
    // `width` repeating column 0 and row `height` repeating row 0: the 2x2
    // footprint of a bilinear lookup is then two 64-bit loads even where it
    // wraps around.
    std::vector<uint32_t> texels;
  };
  // What the lane filters read of a level, as plain data: the eight-lane
  // filter (procedural_texture_avx2.cc, compiled for AVX2) then calls no
  // inline function that other code shares, so the linker cannot hand an AVX2
  // copy of one to code running on a CPU without AVX2.
  struct LevelTable {
    const uint32_t* texels;
    int32_t width_mask, height_mask, stride;
  };
  // An RGB texel value while filtering (one channel per SIMD lane).
  struct Rgb;
  Rgb Bilinear(const Level& level, float s, float t) const;
  Rgb LookupRgb(float s, float t, float lod) const;
  // Fills level_table_ once the levels are built.
  void IndexLevels();
  // SampleQuad() of F::kLanes / 4 quads at once over the float lane type F
  // of simd_lanes.h (texture_lanes.h).
  template <typename F>
  static void SampleLanes(const Quad* const* quads, int max_taps,
                          QuadRgb* const* out);
  // SampleLanes() of two quads in eight AVX2 lanes
  // (procedural_texture_avx2.cc).
  static void SampleQuadPairAvx2(const Quad& quad0, const Quad& quad1,
                                 int max_taps, QuadRgb* out0, QuadRgb* out1);

  std::vector<Level> levels_;
  std::vector<LevelTable> level_table_;
  // level_table_.data() (moves keep it valid) and the coarsest level.
  const LevelTable* level_table_data_ = nullptr;
  int last_level_ = -1;
};

// What kind of pattern a procedural texture shows.
enum class ProceduralPattern {
  kValueNoise,     // fractal value noise through a colour palette
  kGradientNoise,  // fractal gradient (Perlin-style) noise through a palette
  kTurbulence,     // |gradient noise| summed: veins and ridges
  kStripes,        // noise-warped stripes of random direction and frequency
  kCheckers,       // checkerboard with per-cell colours
  kBricks,         // offset rows of rectangular cells with mortar
  kColorField,     // three independent low-frequency noise fields as R, G, B
  kSpots,          // random discs of random colours over a noise background
  kNumPatterns
};

struct ProceduralTextureOptions {
  // Side of the square texture in texels (a power of two, 8 .. 16384).
  int size = 256;
  // Amplitude of the fine noise layered over every pattern (0 = none), so that
  // flat areas still carry the high-frequency detail that registration needs.
  double detail_amplitude = 0.12;

  void Check() const;
};

// A tileable procedural texture: pattern, frequencies, palette and detail all
// drawn from `seed`. The same seed always gives the same texels.
ImageF MakeProceduralTexture(uint64_t seed,
                             const ProceduralTextureOptions& options);
// The same with a given pattern (the others are drawn from `seed`).
ImageF MakeProceduralTexture(uint64_t seed, ProceduralPattern pattern,
                             const ProceduralTextureOptions& options);

// Reads every image file (png, jpg, jpeg, bmp, tif, tiff, webp, ppm) in `dir`,
// sorted by file name, as RGB8 (OpenCV reads BGR; converted). Throws
// regnet::Error naming the directory when it does not exist, holds no readable
// image, or a file fails to decode.
std::vector<ImageRgb8> LoadTextureImages(const std::string& dir);

// Makes a texture from a photograph: resized to size x size (area filter) and
// mirrored into a seamless 2size x 2size tile so wrap-around shows no seams.
ImageF TextureFromImage(const ImageRgb8& image, int size);

struct TextureBankOptions {
  // Number of procedural textures in the bank.
  int num_procedural = 96;
  // Procedural texture parameters (size, detail).
  ProceduralTextureOptions procedural;
  // Directory of texture images (--textures); empty = procedural only.
  std::string image_dir;
  // Side to which image textures are resized before mirroring (a power of two,
  // at most 8192: the mirrored tile is twice as wide).
  int image_size = 256;

  void Check() const;
};

// The textures a synthetic run draws from: procedural ones derived from (seed,
// k) and, with an image directory, one per image file. Textures are built
// lazily on first use (thread-safe), so a short run pays only for what it uses;
// the content of texture k depends only on the seed and k.
class TextureBank {
 public:
  TextureBank(uint64_t seed, const TextureBankOptions& options);

  int size() const { return static_cast<int>(slots_.size()); }
  int num_procedural() const { return options_.num_procedural; }
  // Textures [num_procedural(), size()) come from image files.
  int num_images() const { return size() - num_procedural(); }
  const Texture& Get(int index) const;
  // Width in texels of texture `index` (known without building it).
  int TextureWidth(int index) const;

 private:
  struct Slot {
    std::once_flag once;
    Texture texture;
  };
  uint64_t seed_;
  TextureBankOptions options_;
  std::vector<ImageRgb8> images_;
  std::vector<std::unique_ptr<Slot>> slots_;
};

}  // namespace regnet
