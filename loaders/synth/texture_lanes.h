#pragma once
// Internal to the texture filter (procedural_texture.cc and its AVX2 part
// procedural_texture_avx2.cc): Texture::Sample for F::kLanes / 4 quads at
// once, written once over a float lane type F of simd_lanes.h (F4 for SSE2,
// F8 for AVX2). Every lane does Sample()'s float operations in its order, so
// all widths give the same bits.

#include "loaders/synth/procedural_texture.h"
#include "loaders/synth/simd_lanes.h"

namespace regnet {

template <typename F>
void Texture::SampleLanes(const Quad* const* quads, int max_taps,
                          QuadRgb* const* out) {
  using I = typename F::Int;
  using M = typename F::Mask;
  constexpr int kLanes = F::kLanes;
  constexpr int kQuads = kLanes / 4;
  const auto texture = [&](int j) { return quads[j / 4]->texture[j % 4]; };
  // One mip level per lane: texel pointers, and the index masks and row
  // length as lanes.
  struct LaneLevels {
    const uint32_t* texels[kLanes];
    I width_mask, height_mask, stride;
  };
  const auto lane_levels = [](const LevelTable* const level[kLanes]) {
    LaneLevels l;
    alignas(32) int wm[kLanes], hm[kLanes], stride[kLanes];
    for (int j = 0; j < kLanes; ++j) {
      l.texels[j] = level[j]->texels;
      stride[j] = level[j]->stride;
      wm[j] = level[j]->width_mask;
      hm[j] = level[j]->height_mask;
    }
    l.width_mask = I::Load(wm);
    l.height_mask = I::Load(hm);
    l.stride = I::Load(stride);
    return l;
  };
  const auto uniform_levels = [](const LevelTable& level) {
    LaneLevels l;
    for (int j = 0; j < kLanes; ++j) l.texels[j] = level.texels;
    l.width_mask = I::Set1(level.width_mask);
    l.height_mask = I::Set1(level.height_mask);
    l.stride = I::Set1(level.stride);
    return l;
  };
  const auto floor_to_int = [](F x) {  // FloorToInt()
    const I i = Trunc(x);
    return i + BitsOf(x < ToFloat(i));  // -1 where x < i
  };
  struct Rgb {
    F r, g, b;
  };
  // Bilinear() for every lane. Every lane loads its texels (indices are
  // wrapped into the level whatever the coordinates), so lanes the caller
  // discards need no branch. (Always inlined: as a call it would pass its
  // registers through memory.)
  const auto bilinear = [&](const LaneLevels& level, F s, F t)
                            __attribute__((always_inline))
                                ->Rgb {
    const auto bound = [](F v) {  // BoundTexelCoordinate()
      return Min(F::Set1(Texture::kMaxTexelCoordinate),
                 Max(F::Set1(-Texture::kMaxTexelCoordinate), v));
    };
    const F x = bound(s - F::Set1(0.5f));
    const F y = bound(t - F::Set1(0.5f));
    const I ix = floor_to_int(x);
    const I iy = floor_to_int(y);
    const F ax = x - ToFloat(ix);
    const F ay = y - ToFloat(iy);
    const I x0 = ix & level.width_mask;
    const I y0 = iy & level.height_mask;
    // Row offsets y * stride: both below 2^15 (Texture's constructor checks),
    // so the 16-bit multiply-add gives the exact product in each lane.
    alignas(32) int i00[kLanes], i01[kLanes];
    const I row0 = MulAdd16(y0, level.stride) + x0;
    Store(i00, row0);
    Store(i01, row0 + level.stride);
    // Per lane one 64-bit load: the texels x0 and x0 + 1.
    const auto texels = [&](const int* index, I* left, I* right) {
      F l, r;
      LoadPairs([&](int j) { return level.texels[j] + index[j]; }, &l, &r);
      *left = BitsOf(l);
      *right = BitsOf(r);
    };
    I t00, t10, t01, t11;
    texels(i00, &t00, &t10);
    texels(i01, &t01, &t11);
    const F one = F::Set1(1.0f);
    const F inv255 = F::Set1(1.0f / 255.0f);
    const F bx = one - ax, by = one - ay;
    const F w00 = (bx * by) * inv255;
    const F w10 = (ax * by) * inv255;
    const F w01 = (bx * ay) * inv255;
    const F w11 = (ax * ay) * inv255;
    const auto channel = [&](int k) {
      const auto c = [&](I v) { return ToFloat(Byte(v, k)); };
      F sum = c(t00) * w00;
      sum = sum + c(t10) * w10;
      sum = sum + c(t01) * w01;
      return sum + c(t11) * w11;
    };
    return {channel(0), channel(1), channel(2)};
  };

  const F zero = F::Set1(0.0f);
  const F one = F::Set1(1.0f);
  const F half = F::Set1(0.5f);
  const auto load = [&](const float(Quad::*field)[4]) {
    const float* blocks[kQuads];
    for (int q = 0; q < kQuads; ++q) blocks[q] = quads[q]->*field;
    return F::LoadBlocks(blocks);
  };
  const F s = load(&Quad::s), t = load(&Quad::t);
  const F dsdx = load(&Quad::dsdx), dtdx = load(&Quad::dtdx);
  const F dsdy = load(&Quad::dsdy), dtdy = load(&Quad::dtdy);

  // Sample(): footprint axes, tap count and level of detail.
  const F lx2 = dsdx * dsdx + dtdx * dtdx;
  const F ly2 = dsdy * dsdy + dtdy * dtdy;
  const M y_major = ly2 > lx2;
  const F major_s = Select(y_major, dsdy, dsdx);
  const F major_t = Select(y_major, dtdy, dtdx);
  const F major = Sqrt(Select(y_major, ly2, lx2));
  F minor = Sqrt(Select(y_major, lx2, ly2));
  I taps = I::Set1(1);
  if (max_taps > 1) {
    const M aniso = (major > one) & (major > F::Set1(1.5f) * minor);
    // std::max(a, b) is (a < b ? b : a): Max(b, a). Bounded as in Sample():
    // (-16 > ratio) ? -16 : ratio.
    const F ratio = Max(F::Set1(-16.0f), -major / Max(F::Set1(1e-6f), minor));
    const I wanted = I::Set1(0) - floor_to_int(ratio);
    const I limit = I::Set1(max_taps);
    const I capped = Select(limit > wanted, wanted, limit);
    taps = Select(aniso, capped, taps);
    const F widened = Max(major / ToFloat(capped), minor);
    minor = Select(aniso, widened, major);
  } else {
    minor = major;
  }
  // FastLog2(minor) where minor > 1, else 0.
  const I bits = BitsOf(minor);
  const F exponent = ToFloat((bits >> 23) - I::Set1(128));
  const F mantissa =
      FromBits((bits & I::Set1(0x007FFFFF)) | I::Set1(0x3F800000));
  const F log2 =
      (exponent +
       (F::Set1(-0.34484843f) * mantissa + F::Set1(2.02466578f)) * mantissa) -
      F::Set1(0.67487759f);
  const F lod = Keep(minor > one, log2);
  const F inv_taps = one / ToFloat(taps);
  alignas(32) int lane_taps[kLanes];
  Store(lane_taps, taps);
  int most_taps = lane_taps[0];
  for (int j = 1; j < kLanes; ++j) {
    if (lane_taps[j] > most_taps) most_taps = lane_taps[j];
  }

  // LookupRgb(): the level(s) and blend weight; the same for every tap.
  // Neighbouring pixels mostly see one texture (and one level): then the
  // per-lane tables are broadcasts.
  const Texture* const first_texture = texture(0);
  bool one_texture = true;
  for (int j = 1; j < kLanes; ++j) one_texture &= texture(j) == first_texture;
  I last_i;
  if (one_texture) {
    last_i = I::Set1(first_texture->last_level_);
  } else {
    alignas(32) int last[kLanes];
    for (int j = 0; j < kLanes; ++j) last[j] = texture(j)->last_level_;
    last_i = I::Load(last);
  }
  const M positive = lod > zero;  // false for NaN
  const M beyond = lod >= ToFloat(last_i);
  I l0 = Trunc(lod);
  F blend = F::Set1(2.0f) * (lod - ToFloat(l0));
  blend = blend - half;
  // std::clamp(v, 0, 1): v < 0 ? 0 : (1 < v ? 1 : v).
  blend = Select(blend < zero, zero, Select(one < blend, one, blend));
  l0 = l0 - BitsOf(blend >= one);
  // Single-level lanes: lod <= 0 (level 0), lod >= last (last level), or a
  // blend weight of exactly 0 or 1.
  const M middle = AndNot(beyond, positive);
  l0 = Select(middle, l0, Select(beyond, last_i, I::Set1(0)));
  const M two_levels = middle & ((blend > zero) & (blend < one));
  // 2^-l0 as a float (0 <= l0 < 127): the value of 1.0f / (1 << l0).
  const F scale = FromBits((I::Set1(127) - l0) << 23);
  alignas(32) int level_index[kLanes];
  Store(level_index, l0);
  const int two_mask = Bits(two_levels);
  LaneLevels fine, coarse;
  if (one_texture && Bits(l0 == I::Set1(level_index[0])) == (1 << kLanes) - 1) {
    // One level: a lane with a second level has l0 below the last level, so
    // l0 + 1 exists; the other lanes' coarse lookups are discarded.
    const LevelTable* table = first_texture->level_table_data_ + level_index[0];
    fine = uniform_levels(table[0]);
    coarse = two_mask ? uniform_levels(table[1]) : fine;
  } else {
    const LevelTable* fine_level[kLanes];
    const LevelTable* coarse_level[kLanes];
    for (int j = 0; j < kLanes; ++j) {
      const LevelTable* table = texture(j)->level_table_data_;
      fine_level[j] = &table[level_index[j]];
      // Lanes without a second level read their first one again (discarded).
      coarse_level[j] = &table[level_index[j] + (two_mask >> j & 1)];
    }
    fine = lane_levels(fine_level);
    coarse = two_mask ? lane_levels(coarse_level) : fine;
  }

  // A single tap is Sample()'s direct lookup at (s, t).
  const M single = taps == I::Set1(1);
  Rgb sum = {zero, zero, zero};
  for (int k = 0; k < most_taps; ++k) {
    const I k_i = I::Set1(k);
    const M active = taps > k_i;
    const int active_mask = Bits(active);
    const F a = (ToFloat(k_i) + half) * inv_taps - half;
    const F sk = Select(single, s, s + a * major_s);
    const F tk = Select(single, t, t + a * major_t);
    const F ss = sk * scale, ts = tk * scale;
    Rgb c = bilinear(fine, ss, ts);
    if (active_mask & two_mask) {
      const Rgb c1 = bilinear(coarse, ss * half, ts * half);
      const M m = active & two_levels;
      const auto mix = [&](F c0, F c1) {
        return Select(m, c0 + blend * (c1 - c0), c0);
      };
      c = {mix(c.r, c1.r), mix(c.g, c1.g), mix(c.b, c1.b)};
    }
    sum.r = Select(active, sum.r + c.r, sum.r);
    sum.g = Select(active, sum.g + c.g, sum.g);
    sum.b = Select(active, sum.b + c.b, sum.b);
  }
  const auto store = [&](float(QuadRgb::*field)[4], F v) {
    float* blocks[kQuads];
    for (int q = 0; q < kQuads; ++q) blocks[q] = out[q]->*field;
    StoreBlocks(blocks, v);
  };
  store(&QuadRgb::r, inv_taps * sum.r);
  store(&QuadRgb::g, inv_taps * sum.g);
  store(&QuadRgb::b, inv_taps * sum.b);
}

}  // namespace regnet
