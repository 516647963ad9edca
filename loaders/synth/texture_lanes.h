#pragma once
// Internal to the texture filter (procedural_texture.cc and its AVX2 part
// procedural_texture_avx2.cc): Texture::Sample for L::kQuads quads at once,
// written once over a lane set L so that SSE2 (four lanes) and AVX2 (eight)
// instantiate the same code. Every lane does Sample()'s float operations in
// its order, so all widths give the same bits.
//
// L provides the float and int lane types F and I and static functions:
// Set1 / Set1I, Load / Store of Quad / QuadRgb fields, LoadI / StoreI of int
// arrays, Add Sub Mul Div Min Max Sqrt And AndNot Xor Select, the ordered
// comparisons Lt Gt Ge (masks as F), MoveMask, AddI SubI AndI OrI SelectI SrlI
// SllI MulAdd16 (16-bit multiply-add of the low halves) GtI EqI, Byte (byte
// k of each lane, zero-extended), ToFloat
// (int to float), Trunc (float to int, toward 0), AsI / AsF (bit casts), and
// Texels, which loads per lane the two texels at index[j] of texels[j] (its x0
// and x0 + 1) as the lanes `left` and `right`.

#include "loaders/synth/procedural_texture.h"

namespace regnet {

template <typename L>
void Texture::SampleLanes(const Quad* const* quads, int max_taps,
                          QuadRgb* const* out) {
  using F = typename L::F;
  using I = typename L::I;
  constexpr int kLanes = 4 * L::kQuads;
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
    l.width_mask = L::LoadI(wm);
    l.height_mask = L::LoadI(hm);
    l.stride = L::LoadI(stride);
    return l;
  };
  const auto uniform_levels = [](const LevelTable& level) {
    LaneLevels l;
    for (int j = 0; j < kLanes; ++j) l.texels[j] = level.texels;
    l.width_mask = L::Set1I(level.width_mask);
    l.height_mask = L::Set1I(level.height_mask);
    l.stride = L::Set1I(level.stride);
    return l;
  };
  const auto floor_to_int = [](F x) {  // FloorToInt()
    const I i = L::Trunc(x);
    return L::AddI(i, L::AsI(L::Lt(x, L::ToFloat(i))));  // -1 where x < i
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
      return L::Min(L::Set1(Texture::kMaxTexelCoordinate),
                    L::Max(L::Set1(-Texture::kMaxTexelCoordinate), v));
    };
    const F x = bound(L::Sub(s, L::Set1(0.5f)));
    const F y = bound(L::Sub(t, L::Set1(0.5f)));
    const I ix = floor_to_int(x);
    const I iy = floor_to_int(y);
    const F ax = L::Sub(x, L::ToFloat(ix));
    const F ay = L::Sub(y, L::ToFloat(iy));
    const I x0 = L::AndI(ix, level.width_mask);
    const I y0 = L::AndI(iy, level.height_mask);
    // Row offsets y * stride: both below 2^15 (Texture's constructor checks),
    // so the 16-bit multiply-add gives the exact product in each lane.
    alignas(32) int i00[kLanes], i01[kLanes];
    const I row0 = L::AddI(L::MulAdd16(y0, level.stride), x0);
    L::StoreI(i00, row0);
    L::StoreI(i01, L::AddI(row0, level.stride));
    I t00, t10, t01, t11;
    L::Texels(level.texels, i00, &t00, &t10);
    L::Texels(level.texels, i01, &t01, &t11);
    const F one = L::Set1(1.0f);
    const F inv255 = L::Set1(1.0f / 255.0f);
    const F bx = L::Sub(one, ax), by = L::Sub(one, ay);
    const F w00 = L::Mul(L::Mul(bx, by), inv255);
    const F w10 = L::Mul(L::Mul(ax, by), inv255);
    const F w01 = L::Mul(L::Mul(bx, ay), inv255);
    const F w11 = L::Mul(L::Mul(ax, ay), inv255);
    const auto channel = [&](int k) {
      const auto c = [&](I v) { return L::ToFloat(L::Byte(v, k)); };
      F sum = L::Mul(c(t00), w00);
      sum = L::Add(sum, L::Mul(c(t10), w10));
      sum = L::Add(sum, L::Mul(c(t01), w01));
      return L::Add(sum, L::Mul(c(t11), w11));
    };
    return {channel(0), channel(1), channel(2)};
  };

  const F zero = L::Set1(0.0f);
  const F one = L::Set1(1.0f);
  const F half = L::Set1(0.5f);
  const F s = L::Load(quads, &Quad::s), t = L::Load(quads, &Quad::t);
  const F dsdx = L::Load(quads, &Quad::dsdx),
          dtdx = L::Load(quads, &Quad::dtdx);
  const F dsdy = L::Load(quads, &Quad::dsdy),
          dtdy = L::Load(quads, &Quad::dtdy);

  // Sample(): footprint axes, tap count and level of detail.
  const F lx2 = L::Add(L::Mul(dsdx, dsdx), L::Mul(dtdx, dtdx));
  const F ly2 = L::Add(L::Mul(dsdy, dsdy), L::Mul(dtdy, dtdy));
  const F y_major = L::Gt(ly2, lx2);
  const F major_s = L::Select(y_major, dsdy, dsdx);
  const F major_t = L::Select(y_major, dtdy, dtdx);
  const F major = L::Sqrt(L::Select(y_major, ly2, lx2));
  F minor = L::Sqrt(L::Select(y_major, lx2, ly2));
  I taps = L::Set1I(1);
  if (max_taps > 1) {
    const F aniso =
        L::And(L::Gt(major, one), L::Gt(major, L::Mul(L::Set1(1.5f), minor)));
    // std::max(a, b) is (a < b ? b : a): Max(b, a). Bounded as in Sample():
    // (-16 > ratio) ? -16 : ratio.
    const F ratio = L::Max(
        L::Set1(-16.0f),
        L::Div(L::Xor(major, L::Set1(-0.0f)), L::Max(L::Set1(1e-6f), minor)));
    const I wanted = L::SubI(L::Set1I(0), floor_to_int(ratio));
    const I limit = L::Set1I(max_taps);
    const I capped = L::SelectI(L::GtI(limit, wanted), wanted, limit);
    taps = L::SelectI(L::AsI(aniso), capped, taps);
    const F widened = L::Max(L::Div(major, L::ToFloat(capped)), minor);
    minor = L::Select(aniso, widened, major);
  } else {
    minor = major;
  }
  // FastLog2(minor) where minor > 1, else 0.
  const I bits = L::AsI(minor);
  const F exponent = L::ToFloat(L::SubI(L::SrlI(bits, 23), L::Set1I(128)));
  const F mantissa =
      L::AsF(L::OrI(L::AndI(bits, L::Set1I(0x007FFFFF)), L::Set1I(0x3F800000)));
  const F log2 = L::Sub(
      L::Add(exponent, L::Mul(L::Add(L::Mul(L::Set1(-0.34484843f), mantissa),
                                     L::Set1(2.02466578f)),
                              mantissa)),
      L::Set1(0.67487759f));
  const F lod = L::And(L::Gt(minor, one), log2);
  const F inv_taps = L::Div(one, L::ToFloat(taps));
  alignas(32) int lane_taps[kLanes];
  L::StoreI(lane_taps, taps);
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
    last_i = L::Set1I(first_texture->last_level_);
  } else {
    alignas(32) int last[kLanes];
    for (int j = 0; j < kLanes; ++j) last[j] = texture(j)->last_level_;
    last_i = L::LoadI(last);
  }
  const F positive = L::Gt(lod, zero);  // false for NaN
  const F beyond = L::Ge(lod, L::ToFloat(last_i));
  I l0 = L::Trunc(lod);
  F blend = L::Mul(L::Set1(2.0f), L::Sub(lod, L::ToFloat(l0)));
  blend = L::Sub(blend, half);
  // std::clamp(v, 0, 1): v < 0 ? 0 : (1 < v ? 1 : v).
  blend = L::Select(L::Lt(blend, zero), zero,
                    L::Select(L::Lt(one, blend), one, blend));
  l0 = L::SubI(l0, L::AsI(L::Ge(blend, one)));
  // Single-level lanes: lod <= 0 (level 0), lod >= last (last level), or a
  // blend weight of exactly 0 or 1.
  const F middle = L::AndNot(beyond, positive);
  l0 = L::SelectI(L::AsI(middle), l0,
                  L::SelectI(L::AsI(beyond), last_i, L::Set1I(0)));
  const F two_levels =
      L::And(middle, L::And(L::Gt(blend, zero), L::Lt(blend, one)));
  // 2^-l0 as a float (0 <= l0 < 127): the value of 1.0f / (1 << l0).
  const F scale = L::AsF(L::SllI(L::SubI(L::Set1I(127), l0), 23));
  alignas(32) int level_index[kLanes];
  L::StoreI(level_index, l0);
  const int two_mask = L::MoveMask(two_levels);
  LaneLevels fine, coarse;
  if (one_texture && L::MoveMask(L::AsF(L::EqI(
                         l0, L::Set1I(level_index[0])))) == (1 << kLanes) - 1) {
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
  const F single = L::AsF(L::EqI(taps, L::Set1I(1)));
  Rgb sum = {zero, zero, zero};
  for (int k = 0; k < most_taps; ++k) {
    const I k_i = L::Set1I(k);
    const F active = L::AsF(L::GtI(taps, k_i));
    const int active_mask = L::MoveMask(active);
    const F a = L::Sub(L::Mul(L::Add(L::ToFloat(k_i), half), inv_taps), half);
    const F sk = L::Select(single, s, L::Add(s, L::Mul(a, major_s)));
    const F tk = L::Select(single, t, L::Add(t, L::Mul(a, major_t)));
    const F ss = L::Mul(sk, scale), ts = L::Mul(tk, scale);
    Rgb c = bilinear(fine, ss, ts);
    if (active_mask & two_mask) {
      const Rgb c1 = bilinear(coarse, L::Mul(ss, half), L::Mul(ts, half));
      const F m = L::And(active, two_levels);
      const auto mix = [&](F c0, F c1) {
        return L::Select(m, L::Add(c0, L::Mul(blend, L::Sub(c1, c0))), c0);
      };
      c = {mix(c.r, c1.r), mix(c.g, c1.g), mix(c.b, c1.b)};
    }
    sum.r = L::Select(active, L::Add(sum.r, c.r), sum.r);
    sum.g = L::Select(active, L::Add(sum.g, c.g), sum.g);
    sum.b = L::Select(active, L::Add(sum.b, c.b), sum.b);
  }
  L::Store(out, &QuadRgb::r, L::Mul(inv_taps, sum.r));
  L::Store(out, &QuadRgb::g, L::Mul(inv_taps, sum.g));
  L::Store(out, &QuadRgb::b, L::Mul(inv_taps, sum.b));
}

}  // namespace regnet
