// Texture::SampleQuadPairAvx2: Texture::SampleQuad for two quads in the eight
// lanes of AVX2 registers (lanes 0-3: quad0, lanes 4-7: quad1). Only this file
// is compiled with -mavx2 (loaders/CMakeLists.txt), and Texture::SampleQuads
// calls it only where the CPU has AVX2. Per lane it does SampleQuad's float
// operations in SampleQuad's order; the file is built without FMA and with
// -ffp-contract=off, so no product and sum are fused and the two give the same
// bits (the recorded-pixel tests run both). It reads plain data only (Quad,
// LevelTable) and calls no inline function of the headers it includes, so the
// linker has no AVX2 copy of a shared function to choose for other code.
#include <immintrin.h>

#include "loaders/procedural_texture.h"

namespace regnet {
namespace {

inline __m256 Set1(float x) { return _mm256_set1_ps(x); }
inline __m256i Set1i(int x) { return _mm256_set1_epi32(x); }
inline __m256 Select(__m256 mask, __m256 a, __m256 b) {
  return _mm256_or_ps(_mm256_and_ps(mask, a), _mm256_andnot_ps(mask, b));
}
inline __m256i SelectInt(__m256i mask, __m256i a, __m256i b) {
  return _mm256_or_si256(_mm256_and_si256(mask, a),
                         _mm256_andnot_si256(mask, b));
}
// Ordered comparisons: false for NaN, as SSE's cmplt / cmpgt / cmpge.
inline __m256 Less(__m256 a, __m256 b) {
  return _mm256_cmp_ps(a, b, _CMP_LT_OQ);
}
inline __m256 Greater(__m256 a, __m256 b) {
  return _mm256_cmp_ps(a, b, _CMP_GT_OQ);
}
inline __m256 GreaterEqual(__m256 a, __m256 b) {
  return _mm256_cmp_ps(a, b, _CMP_GE_OQ);
}
inline __m256i FloorToInt8(__m256 x) {
  const __m256i i = _mm256_cvttps_epi32(x);
  return _mm256_add_epi32(i,
                          _mm256_castps_si256(Less(x, _mm256_cvtepi32_ps(i))));
}
inline __m256 FastLog28(__m256 x) {
  const __m256i bits = _mm256_castps_si256(x);
  const __m256 exponent = _mm256_cvtepi32_ps(
      _mm256_sub_epi32(_mm256_srli_epi32(bits, 23), Set1i(128)));
  const __m256 m = _mm256_castsi256_ps(_mm256_or_si256(
      _mm256_and_si256(bits, Set1i(0x007FFFFF)), Set1i(0x3F800000)));
  const __m256 p = _mm256_mul_ps(
      _mm256_add_ps(_mm256_mul_ps(Set1(-0.34484843f), m), Set1(2.02466578f)),
      m);
  return _mm256_sub_ps(_mm256_add_ps(exponent, p), Set1(0.67487759f));
}
// Lanes 0-3 from a, 4-7 from b.
inline __m256 Join(const float* a, const float* b) {
  return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_load_ps(a)),
                              _mm_load_ps(b), 1);
}
inline void Split(__m256 v, float* a, float* b) {
  _mm_store_ps(a, _mm256_castps256_ps128(v));
  _mm_store_ps(b, _mm256_extractf128_ps(v, 1));
}

struct Rgb8 {
  __m256 r, g, b;
};

// One mip level per lane: texel pointers, and the index masks and row length
// as lanes.
struct LaneLevels {
  const uint32_t* texels[8];
  __m256i width_mask, height_mask, stride;
};

}  // namespace

void Texture::SampleQuadPairAvx2(const Quad& quad0, const Quad& quad1,
                                 int max_taps, QuadRgb* out0, QuadRgb* out1) {
  const Quad* const quads[2] = {&quad0, &quad1};
  const auto texture = [&](int j) { return quads[j >> 2]->texture[j & 3]; };
  const auto lane_levels = [](const LevelTable* const level[8]) {
    LaneLevels l;
    alignas(32) int wm[8], hm[8], stride[8];
    for (int j = 0; j < 8; ++j) {
      l.texels[j] = level[j]->texels;
      stride[j] = level[j]->stride;
      wm[j] = level[j]->width_mask;
      hm[j] = level[j]->height_mask;
    }
    l.width_mask = _mm256_load_si256(reinterpret_cast<const __m256i*>(wm));
    l.height_mask = _mm256_load_si256(reinterpret_cast<const __m256i*>(hm));
    l.stride = _mm256_load_si256(reinterpret_cast<const __m256i*>(stride));
    return l;
  };
  // SampleQuad's bilinear() for eight lanes.
  const auto bilinear = [](const LaneLevels& level, __m256 s, __m256 t)
                            __attribute__((always_inline))
                                ->Rgb8 {
    const auto bound = [](__m256 v) {  // BoundTexelCoordinate()
      return _mm256_min_ps(Set1(1073741824.0f),
                           _mm256_max_ps(Set1(-1073741824.0f), v));
    };
    const __m256 x = bound(_mm256_sub_ps(s, Set1(0.5f)));
    const __m256 y = bound(_mm256_sub_ps(t, Set1(0.5f)));
    const __m256i ix = FloorToInt8(x);
    const __m256i iy = FloorToInt8(y);
    const __m256 ax = _mm256_sub_ps(x, _mm256_cvtepi32_ps(ix));
    const __m256 ay = _mm256_sub_ps(y, _mm256_cvtepi32_ps(iy));
    const __m256i x0 = _mm256_and_si256(ix, level.width_mask);
    const __m256i y0 = _mm256_and_si256(iy, level.height_mask);
    alignas(32) int i00[8];
    _mm256_store_si256(
        reinterpret_cast<__m256i*>(i00),
        _mm256_add_epi32(_mm256_madd_epi16(y0, level.stride), x0));
    alignas(32) int stride[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(stride), level.stride);
    const uint32_t* const* p = level.texels;
    // Per lane one 64-bit load per row (texels x0 and x0 + 1); lanes 0, 1 and
    // 4, 5 share register `low`, 2, 3 and 6, 7 `high`, so the in-lane
    // shuffles sort them as SampleQuad does.
    const auto row = [&](int dy, __m256i* left, __m256i* right) {
      const auto pair = [&](int j) {
        return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(
            p[j] + i00[j] + (dy ? stride[j] : 0)));
      };
      const auto two = [&](int j) {
        return _mm_unpacklo_epi64(pair(j), pair(j + 1));
      };
      const __m256 low = _mm256_castsi256_ps(
          _mm256_inserti128_si256(_mm256_castsi128_si256(two(0)), two(4), 1));
      const __m256 high = _mm256_castsi256_ps(
          _mm256_inserti128_si256(_mm256_castsi128_si256(two(2)), two(6), 1));
      *left = _mm256_castps_si256(
          _mm256_shuffle_ps(low, high, _MM_SHUFFLE(2, 0, 2, 0)));
      *right = _mm256_castps_si256(
          _mm256_shuffle_ps(low, high, _MM_SHUFFLE(3, 1, 3, 1)));
    };
    __m256i t00, t10, t01, t11;
    row(0, &t00, &t10);
    row(1, &t01, &t11);
    const __m256 one = Set1(1.0f);
    const __m256 inv255 = Set1(1.0f / 255.0f);
    const __m256 bx = _mm256_sub_ps(one, ax), by = _mm256_sub_ps(one, ay);
    const __m256 w00 = _mm256_mul_ps(_mm256_mul_ps(bx, by), inv255);
    const __m256 w10 = _mm256_mul_ps(_mm256_mul_ps(ax, by), inv255);
    const __m256 w01 = _mm256_mul_ps(_mm256_mul_ps(bx, ay), inv255);
    const __m256 w11 = _mm256_mul_ps(_mm256_mul_ps(ax, ay), inv255);
    const __m256i byte = Set1i(255);
    const auto channel = [&](int shift) {
      const auto c = [&](__m256i v) {
        return _mm256_cvtepi32_ps(
            _mm256_and_si256(_mm256_srli_epi32(v, shift), byte));
      };
      __m256 sum = _mm256_mul_ps(c(t00), w00);
      sum = _mm256_add_ps(sum, _mm256_mul_ps(c(t10), w10));
      sum = _mm256_add_ps(sum, _mm256_mul_ps(c(t01), w01));
      return _mm256_add_ps(sum, _mm256_mul_ps(c(t11), w11));
    };
    return {channel(0), channel(8), channel(16)};
  };

  const __m256 zero = _mm256_setzero_ps();
  const __m256 one = Set1(1.0f);
  const __m256 half = Set1(0.5f);
  const __m256 s = Join(quad0.s, quad1.s), t = Join(quad0.t, quad1.t);
  const __m256 dsdx = Join(quad0.dsdx, quad1.dsdx);
  const __m256 dtdx = Join(quad0.dtdx, quad1.dtdx);
  const __m256 dsdy = Join(quad0.dsdy, quad1.dsdy);
  const __m256 dtdy = Join(quad0.dtdy, quad1.dtdy);

  // Sample(): footprint axes, tap count and level of detail.
  const __m256 lx2 =
      _mm256_add_ps(_mm256_mul_ps(dsdx, dsdx), _mm256_mul_ps(dtdx, dtdx));
  const __m256 ly2 =
      _mm256_add_ps(_mm256_mul_ps(dsdy, dsdy), _mm256_mul_ps(dtdy, dtdy));
  const __m256 y_major = Greater(ly2, lx2);
  const __m256 major_s = Select(y_major, dsdy, dsdx);
  const __m256 major_t = Select(y_major, dtdy, dtdx);
  const __m256 major = _mm256_sqrt_ps(Select(y_major, ly2, lx2));
  __m256 minor = _mm256_sqrt_ps(Select(y_major, lx2, ly2));
  __m256i taps = Set1i(1);
  if (max_taps > 1) {
    const __m256 aniso = _mm256_and_ps(
        Greater(major, one), Greater(major, _mm256_mul_ps(Set1(1.5f), minor)));
    const __m256 ratio = _mm256_max_ps(
        Set1(-16.0f), _mm256_div_ps(_mm256_xor_ps(major, Set1(-0.0f)),
                                    _mm256_max_ps(Set1(1e-6f), minor)));
    const __m256i wanted =
        _mm256_sub_epi32(_mm256_setzero_si256(), FloorToInt8(ratio));
    const __m256i limit = Set1i(max_taps);
    const __m256i capped =
        SelectInt(_mm256_cmpgt_epi32(limit, wanted), wanted, limit);
    taps = SelectInt(_mm256_castps_si256(aniso), capped, taps);
    const __m256 widened =
        _mm256_max_ps(_mm256_div_ps(major, _mm256_cvtepi32_ps(capped)), minor);
    minor = Select(aniso, widened, major);
  } else {
    minor = major;
  }
  const __m256 lod = _mm256_and_ps(Greater(minor, one), FastLog28(minor));
  const __m256 inv_taps = _mm256_div_ps(one, _mm256_cvtepi32_ps(taps));
  alignas(32) int lane_taps[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lane_taps), taps);
  int most_taps = lane_taps[0];
  for (int j = 1; j < 8; ++j) {
    if (lane_taps[j] > most_taps) most_taps = lane_taps[j];
  }

  // LookupRgb(): the level(s) and blend weight; the same for every tap.
  alignas(32) int last[8];
  for (int j = 0; j < 8; ++j) last[j] = texture(j)->last_level_;
  const __m256i last_i =
      _mm256_load_si256(reinterpret_cast<const __m256i*>(last));
  const __m256 positive = Greater(lod, zero);
  const __m256 beyond = GreaterEqual(lod, _mm256_cvtepi32_ps(last_i));
  __m256i l0 = _mm256_cvttps_epi32(lod);
  __m256 blend =
      _mm256_mul_ps(Set1(2.0f), _mm256_sub_ps(lod, _mm256_cvtepi32_ps(l0)));
  blend = _mm256_sub_ps(blend, half);
  blend = Select(Less(blend, zero), zero, Select(Less(one, blend), one, blend));
  l0 = _mm256_sub_epi32(l0, _mm256_castps_si256(GreaterEqual(blend, one)));
  const __m256 middle = _mm256_andnot_ps(beyond, positive);
  l0 = SelectInt(
      _mm256_castps_si256(middle), l0,
      SelectInt(_mm256_castps_si256(beyond), last_i, _mm256_setzero_si256()));
  const __m256 two_levels = _mm256_and_ps(
      middle, _mm256_and_ps(Greater(blend, zero), Less(blend, one)));
  const __m256 scale = _mm256_castsi256_ps(
      _mm256_slli_epi32(_mm256_sub_epi32(Set1i(127), l0), 23));
  alignas(32) int level_index[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(level_index), l0);
  const LevelTable* fine_level[8];
  const LevelTable* coarse_level[8];
  const int two_mask = _mm256_movemask_ps(two_levels);
  for (int j = 0; j < 8; ++j) {
    const LevelTable* table = texture(j)->level_table_data_;
    fine_level[j] = &table[level_index[j]];
    coarse_level[j] = &table[level_index[j] + (two_mask >> j & 1)];
  }
  const LaneLevels fine = lane_levels(fine_level);
  LaneLevels coarse = fine;
  if (two_mask) coarse = lane_levels(coarse_level);

  const __m256 single = _mm256_castsi256_ps(_mm256_cmpeq_epi32(taps, Set1i(1)));
  Rgb8 sum = {zero, zero, zero};
  for (int k = 0; k < most_taps; ++k) {
    const __m256i k_i = Set1i(k);
    const __m256 active = _mm256_castsi256_ps(_mm256_cmpgt_epi32(taps, k_i));
    const int active_mask = _mm256_movemask_ps(active);
    const __m256 a = _mm256_sub_ps(
        _mm256_mul_ps(_mm256_add_ps(_mm256_cvtepi32_ps(k_i), half), inv_taps),
        half);
    const __m256 sk =
        Select(single, s, _mm256_add_ps(s, _mm256_mul_ps(a, major_s)));
    const __m256 tk =
        Select(single, t, _mm256_add_ps(t, _mm256_mul_ps(a, major_t)));
    const __m256 ss = _mm256_mul_ps(sk, scale), ts = _mm256_mul_ps(tk, scale);
    Rgb8 c = bilinear(fine, ss, ts);
    if (active_mask & two_mask) {
      const Rgb8 c1 =
          bilinear(coarse, _mm256_mul_ps(ss, half), _mm256_mul_ps(ts, half));
      const __m256 m = _mm256_and_ps(active, two_levels);
      c.r = Select(
          m, _mm256_add_ps(c.r, _mm256_mul_ps(blend, _mm256_sub_ps(c1.r, c.r))),
          c.r);
      c.g = Select(
          m, _mm256_add_ps(c.g, _mm256_mul_ps(blend, _mm256_sub_ps(c1.g, c.g))),
          c.g);
      c.b = Select(
          m, _mm256_add_ps(c.b, _mm256_mul_ps(blend, _mm256_sub_ps(c1.b, c.b))),
          c.b);
    }
    sum.r = Select(active, _mm256_add_ps(sum.r, c.r), sum.r);
    sum.g = Select(active, _mm256_add_ps(sum.g, c.g), sum.g);
    sum.b = Select(active, _mm256_add_ps(sum.b, c.b), sum.b);
  }
  Split(_mm256_mul_ps(inv_taps, sum.r), out0->r, out1->r);
  Split(_mm256_mul_ps(inv_taps, sum.g), out0->g, out1->g);
  Split(_mm256_mul_ps(inv_taps, sum.b), out0->b, out1->b);
}

}  // namespace regnet
