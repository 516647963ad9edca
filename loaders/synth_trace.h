#pragma once
// Internal to the synthetic renderer (synth_renderer.cc and its AVX2 part
// synth_renderer_avx2.cc): the nearest-hit search for a packet of camera rays,
// written once over a SIMD lane type so each instruction set instantiates it
// with its own lanes. Every lane does the same float operations whatever the
// lane width, so all widths give the same hits bit for bit.

#include "loaders/synth_scene.h"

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
// type with static Set1 / Load, Store, arithmetic, Min / Max / Sqrt / Abs,
// comparisons giving a mask type with &, Select and Bits.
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

// TraceLanes over eight AVX2 lanes (synth_renderer_avx2.cc); call only where
// UseAvx2() holds.
void TraceLanes8Avx2(const TraceShape* shapes, const int* candidates,
                     int num_candidates, const float* ray_a, const float* ray_b,
                     float* t, int* primitive, int* face);

}  // namespace synth_internal
}  // namespace regnet
