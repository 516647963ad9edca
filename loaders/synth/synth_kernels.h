#pragma once
// Internal to the synthetic generator (synth_renderer.cc, synth_generator.cc
// and their AVX2 kernels in synth_avx2.cc). The nearest-hit search for a
// packet of camera rays is written once over a lane type of simd_lanes.h, so
// each instruction set instantiates it with its own lanes; every lane does the
// same float operations whatever the lane width, so all widths give the same
// hits bit for bit. The AVX2 entry points take plain data and are called only
// where UseAvx2() holds.

#include <cstdint>

#include "core/geometry/camera.h"
#include "loaders/synth/simd_lanes.h"
#include "loaders/synth/synth_scene.h"

namespace regnet {
namespace synth_internal {

// One primitive as the tracer sees it from one view, in float: plain data, so
// code compiled for another instruction set reads it without calling any
// shared inline function.
struct TraceShape {
  SynthShape shape = SynthShape::kBox;
  // Rotation from the camera frame to the primitive's local frame, and the
  // camera centre in local coordinates.
  float m[3][3];
  float origin[3];
  // Room / box slabs: -half_size - origin and half_size - origin.
  float slab_lo[3];
  float slab_hi[3];
  // Plane: half extents along local x and y.
  float half_x = 0.0f, half_y = 0.0f;
  // Sphere: |origin|^2 - radius^2 (< 0: the camera is inside).
  float sphere_c = 0.0f;
};

// Nearest hits of the camera rays (a_j, b_j, 1), one per lane j < F::kLanes,
// among the room (shapes[0]) and shapes[candidates[0 .. num_candidates)]: t[j]
// receives the camera-z depth (the ray parameter; +inf for no hit),
// primitive[j] the primitive (-1: none) and face[j] its face. F is a float lane
// type of simd_lanes.h (F4 or F8).
template <typename F>
void TraceLanes(const TraceShape* shapes, const int* candidates,
                int num_candidates, const float* ray_a, const float* ray_b,
                float* t, int* primitive, int* face) {
  constexpr int kLanes = F::kLanes;
  constexpr float kEps = 1e-6f;
  const float inf_value = __builtin_inff();
  const F a = F::Load(ray_a), b = F::Load(ray_b);
  const F inf = F::Set1(inf_value), eps = F::Set1(kEps);
  const F zero = F::Set1(0.0f);
  // local_from_cam * (a, b, 1).
  const auto direction = [&](const TraceShape& l, F d[3]) {
    for (int k = 0; k < 3; ++k) {
      d[k] = F::Set1(l.m[k][0]) * a +
             (F::Set1(l.m[k][1]) * b + F::Set1(l.m[k][2]));
    }
  };
  F best = inf;
  alignas(32) float faces[kLanes];
  for (int j = 0; j < kLanes; ++j) primitive[j] = -1;
  const auto take = [&](auto hit, F t_hit, F face_hit, int index) {
    const int bits = Bits(hit);
    if (!bits) return;
    best = Select(hit, t_hit, best);
    Store(faces, face_hit);
    for (int j = 0; j < kLanes; ++j) {
      if (bits >> j & 1) {
        primitive[j] = index;
        face[j] = static_cast<int>(faces[j]);
      }
    }
  };
  // The room (primitive 0), seen from inside: the exit of the slab test. An
  // axis the ray runs parallel to gives -inf and +inf, so it never decides.
  {
    const TraceShape& l = shapes[0];
    F d[3];
    direction(l, d);
    F t_near = F::Set1(-inf_value), t_far = inf, face_hit = F::Set1(-1.0f);
    for (int k = 0; k < 3; ++k) {
      const F inv = F::Set1(1.0f) / d[k];
      const F t_lo = F::Set1(l.slab_lo[k]) * inv;
      const F t_hi = F::Set1(l.slab_hi[k]) * inv;
      t_near = Max(t_near, Min(t_lo, t_hi));
      const F leave = Max(t_lo, t_hi);
      const auto closer = leave < t_far;
      t_far = Select(closer, leave, t_far);
      face_hit = Select(
          closer,
          Select(d[k] > zero, F::Set1(2.0f * k + 1.0f), F::Set1(2.0f * k)),
          face_hit);
    }
    take((t_near < t_far) & (t_far > eps) & (face_hit >= zero), t_far, face_hit,
         0);
  }
  for (int c = 0; c < num_candidates; ++c) {
    const int i = candidates[c];
    const TraceShape& l = shapes[i];
    F d[3];
    direction(l, d);
    switch (l.shape) {
      case SynthShape::kBox: {
        // Slab test: entering through the face facing the ray.
        F t_near = F::Set1(-inf_value), t_far = inf, face_hit = F::Set1(-1.0f);
        for (int k = 0; k < 3; ++k) {
          const F inv = F::Set1(1.0f) / d[k];
          const F t_lo = F::Set1(l.slab_lo[k]) * inv;
          const F t_hi = F::Set1(l.slab_hi[k]) * inv;
          const F enter = Min(t_lo, t_hi);
          const auto deeper = enter > t_near;
          t_near = Select(deeper, enter, t_near);
          face_hit = Select(
              deeper,
              Select(d[k] > zero, F::Set1(2.0f * k), F::Set1(2.0f * k + 1.0f)),
              face_hit);
          t_far = Min(t_far, Max(t_lo, t_hi));
        }
        take((t_near <= t_far) & (t_near > eps) & (t_near < best) &
                 (face_hit >= zero),
             t_near, face_hit, i);
        break;
      }
      case SynthShape::kPlane: {
        const F t_hit = F::Set1(-l.origin[2]) / d[2];
        const F x = F::Set1(l.origin[0]) + t_hit * d[0];
        const F y = F::Set1(l.origin[1]) + t_hit * d[1];
        take((Abs(x) <= F::Set1(l.half_x)) & (Abs(y) <= F::Set1(l.half_y)) &
                 (t_hit > eps) & (t_hit < best),
             t_hit, zero, i);
        break;
      }
      case SynthShape::kSphere: {
        if (l.sphere_c < 0.0f) break;  // the camera is inside
        const F o0 = F::Set1(l.origin[0]), o1 = F::Set1(l.origin[1]),
                o2 = F::Set1(l.origin[2]);
        const F qa = (d[0] * d[0] + d[1] * d[1]) + d[2] * d[2];
        const F qb = (o0 * d[0] + o1 * d[1]) + o2 * d[2];
        const F disc = qb * qb - qa * F::Set1(l.sphere_c);
        const F t_hit = (zero - qb - Sqrt(Max(disc, zero))) / qa;
        take((disc >= zero) & (t_hit > eps) & (t_hit < best), t_hit, zero, i);
        break;
      }
      case SynthShape::kRoom:
        break;  // only primitive 0 is a room
    }
  }
  Store(t, best);
}

// TraceLanes over eight AVX2 lanes.
void TraceLanes8Avx2(const TraceShape* shapes, const int* candidates,
                     int num_candidates, const float* ray_a, const float* ray_b,
                     float* t, int* primitive, int* face);

// What CovisibleFraction() computes per pixel of v0, in its double
// arithmetic: the point p = z0 (m (x + 0.5, y + 0.5, 1)) + t in v1's frame,
// projected with v1's intrinsics, counts when it lies in front of v1 and
// inside its image and |p.z - z1| <= tolerance p.z for v1's depth z1 at the
// nearest pixel (z1 > 0).
struct CovisibilityProblem {
  const float* depth0 = nullptr;  // v0's depth, width0 x height0
  int width0 = 0, height0 = 0;
  const float* depth1 = nullptr;  // v1's depth, width1 x height1
  int width1 = 0, height1 = 0;
  double m[3][3];  // cam1_from_cam0 rotation times v0's inverse intrinsics
  double t[3];     // cam1_from_cam0 translation
  PinholeCamera camera1;  // v1's intrinsics
  double tolerance = 0.0;
};
// The number of co-visible pixels among columns [0, 4 * (width0 / 4)) of
// every row, four at a time in AVX2 double lanes with the scalar code's
// operations per lane (so the same decisions).
int64_t CountCovisibleAvx2(const CovisibilityProblem& problem);

// One image row of ApplyPhotometric(): per pixel with falloff f = 1 -
// ((vignetting (dx2[x] + dy2)) inv_r2) and per channel c, v = clamp01((gain_c
// radiance + bias_c) f), then the response table, then + sigma noise, then
// the byte clamp01(v) 255 + 0.5 truncated.
struct PhotometricRow {
  const float* radiance = nullptr;  // 3 * width interleaved RGB values
  uint8_t* out = nullptr;           // 3 * width bytes
  const float* noise = nullptr;     // unit normal values, 3 per pixel
  const float* dx2 = nullptr;       // width squared column offsets
  const float* lut = nullptr;       // 4098 response values; null: identity
  int width = 0;
  float dy2 = 0.0f;
  // Gain and bias of interleaved value k's channel k % 3, for the three
  // registers of a group of up to eight pixels.
  float gain[24], bias[24];
  float vignetting = 0.0f, inv_r2 = 0.0f, sigma = 0.0f;
  bool add_noise = false;
};

#if defined(__SSE2__)  // int lanes
// The row's pixels from x on, F::kLanes at a time while a whole group fits,
// with per lane the float operations of ApplyPhotometric()'s scalar code;
// returns the first pixel not done. F is a float lane type of simd_lanes.h
// with int lanes (F4 with SSE2, F8).
template <typename F>
int PhotometricRowLanes(const PhotometricRow& row, int x) {
  using I = typename F::Int;
  constexpr int kLanes = F::kLanes;
  const F zero = F::Set1(0.0f), one = F::Set1(1.0f);
  const auto clamp01 = [&](F v) {  // std::clamp(v, 0, 1)
    v = Select(one < v, one, v);
    return Drop(v < zero, v);
  };
  // Of the 3 kLanes values of a group of pixels, register g holds values
  // kLanes g .. kLanes g + kLanes - 1.
  F gain[3], bias[3];
  for (int g = 0; g < 3; ++g) {
    gain[g] = F::Load(row.gain + kLanes * g);
    bias[g] = F::Load(row.bias + kLanes * g);
  }
  const F vignetting = F::Set1(row.vignetting);
  const F inv_r2 = F::Set1(row.inv_r2);
  const F dy2 = F::Set1(row.dy2);
  const F sigma = F::Set1(row.sigma);
  const F table_size = F::Set1(4096.0f);
  // Locals, which the byte stores cannot alias.
  const float* const radiance = row.radiance;
  uint8_t* const out = row.out;
  const float* const noise = row.add_noise ? row.noise : nullptr;
  const float* const lut = row.lut;
  const int end = x + (row.width - x) / kLanes * kLanes;
  for (; x < end; x += kLanes) {
    const F falloff =
        one - (vignetting * (F::Load(row.dx2 + x) + dy2)) * inv_r2;
    // Per value, the falloff of its pixel.
    const F f[3] = {simd::SpreadToRgb<0>(falloff),
                    simd::SpreadToRgb<1>(falloff),
                    simd::SpreadToRgb<2>(falloff)};
    I q[3];
    for (int g = 0; g < 3; ++g) {
      const size_t value = 3 * static_cast<size_t>(x) + kLanes * g;
      F v = clamp01((gain[g] * F::Load(radiance + value) + bias[g]) * f[g]);
      if (lut) {
        const F fl = v * table_size;
        const I i = Trunc(fl);
        alignas(32) int is[kLanes];
        Store(is, i);
        // lut[i] and lut[i + 1] by one 64-bit load per lane (AVX2 gathers
        // are slower on some CPUs).
        F l0, l1;
        LoadPairs([&](int j) { return lut + is[j]; }, &l0, &l1);
        v = l0 + (fl - ToFloat(i)) * (l1 - l0);
      }
      if (noise) v = v + sigma * F::Load(noise + value);
      q[g] = Trunc(clamp01(v) * F::Set1(255.0f) + F::Set1(0.5f));
    }
    StoreBytes(out + 3 * static_cast<size_t>(x), q);
  }
  return x;
}
#endif

// PhotometricRowLanes over eight AVX2 lanes from pixel 0; returns the first
// pixel not done, 8 * (width / 8).
int PhotometricRowAvx2(const PhotometricRow& row);

}  // namespace synth_internal
}  // namespace regnet
