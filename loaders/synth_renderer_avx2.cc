// The renderer's packet tracer over eight AVX2 lanes. Only this file is
// compiled with -mavx2 (loaders/CMakeLists.txt) and it runs only where the CPU
// has AVX2. No FMA and no contraction, so each lane does the float operations
// of the four-lane tracer and finds the same hits. The lane type lives in an
// unnamed namespace and TraceLanes reads plain data, so no function compiled
// here can stand in for one that code on other CPUs calls.
#include <immintrin.h>

#include "loaders/synth_trace.h"

namespace regnet {
namespace synth_internal {
namespace {

struct F8 {
  static constexpr int kLanes = 8;
  static F8 Set1(float x) { return {_mm256_set1_ps(x)}; }
  static F8 Load(const float* p) { return {_mm256_loadu_ps(p)}; }
  __m256 v;
};
struct M8 {
  __m256 v;
};
inline void Store(float* p, F8 a) { _mm256_storeu_ps(p, a.v); }
inline F8 operator+(F8 a, F8 b) { return {_mm256_add_ps(a.v, b.v)}; }
inline F8 operator-(F8 a, F8 b) { return {_mm256_sub_ps(a.v, b.v)}; }
inline F8 operator*(F8 a, F8 b) { return {_mm256_mul_ps(a.v, b.v)}; }
inline F8 operator/(F8 a, F8 b) { return {_mm256_div_ps(a.v, b.v)}; }
// SSE's operand order: a < b ? a : b and a > b ? a : b.
inline F8 Min(F8 a, F8 b) { return {_mm256_min_ps(a.v, b.v)}; }
inline F8 Max(F8 a, F8 b) { return {_mm256_max_ps(a.v, b.v)}; }
inline F8 Sqrt(F8 a) { return {_mm256_sqrt_ps(a.v)}; }
inline F8 Abs(F8 a) { return {_mm256_andnot_ps(_mm256_set1_ps(-0.0f), a.v)}; }
// Ordered comparisons (false for NaN), as SSE's.
inline M8 operator<(F8 a, F8 b) {
  return {_mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ)};
}
inline M8 operator<=(F8 a, F8 b) {
  return {_mm256_cmp_ps(a.v, b.v, _CMP_LE_OQ)};
}
inline M8 operator>(F8 a, F8 b) {
  return {_mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ)};
}
inline M8 operator>=(F8 a, F8 b) {
  return {_mm256_cmp_ps(a.v, b.v, _CMP_GE_OQ)};
}
inline M8 operator&(M8 a, M8 b) { return {_mm256_and_ps(a.v, b.v)}; }
inline F8 Select(M8 m, F8 a, F8 b) { return {_mm256_blendv_ps(b.v, a.v, m.v)}; }
inline int Bits(M8 m) { return _mm256_movemask_ps(m.v); }

}  // namespace

void TraceLanes8Avx2(const TraceShape* shapes, const int* candidates,
                     int num_candidates, const float* ray_a, const float* ray_b,
                     float* t, int* primitive, int* face) {
  TraceLanes<F8>(shapes, candidates, num_candidates, ray_a, ray_b, t, primitive,
                 face);
}

}  // namespace synth_internal
}  // namespace regnet
