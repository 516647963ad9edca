// The renderer's packet tracer over eight AVX2 lanes. Only this file is
// compiled with -mavx2 (loaders/CMakeLists.txt) and it runs only where the CPU
// has AVX2. No FMA and no contraction, so each lane does the float operations
// of the four-lane tracer and finds the same hits. The lane type lives in an
// unnamed namespace and TraceLanes reads plain data, so no function compiled
// here can stand in for one that code on other CPUs calls.
#include <immintrin.h>

#include "loaders/synth/avx2_pairs.h"
#include "loaders/synth/synth_kernels.h"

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

int64_t CountCovisibleAvx2(const CovisibilityProblem& problem) {
  const CovisibilityProblem& c = problem;
  const __m256d zero = _mm256_setzero_pd();
  const __m256d half = _mm256_set1_pd(0.5);
  const __m256d lane = _mm256_setr_pd(0.0, 1.0, 2.0, 3.0);
  const __m256d w1 = _mm256_set1_pd(c.width1), h1 = _mm256_set1_pd(c.height1);
  const __m256d sign = _mm256_set1_pd(-0.0);
  const __m128i stride1 = _mm_set1_epi32(c.width1);
  const auto splat = [](double v) { return _mm256_set1_pd(v); };
  int64_t count = 0;
  for (int y = 0; y < c.height0; ++y) {
    const double yy = y + 0.5;
    // (m_k0 x' + m_k1 y') + m_k2 per row k, the product m * (x', y', 1) in
    // Eigen's order; m_k1 y' is the same for the whole image row.
    __m256d m0[3], r[3], m2[3];
    for (int k = 0; k < 3; ++k) {
      m0[k] = splat(c.m[k][0]);
      r[k] = splat(c.m[k][1] * yy);
      m2[k] = splat(c.m[k][2]);
    }
    const float* row0 = c.depth0 + static_cast<size_t>(y) * c.width0;
    for (int x = 0; x + 4 <= c.width0; x += 4) {
      const __m256d z = _mm256_cvtps_pd(_mm_loadu_ps(row0 + x));
      const __m256d valid = _mm256_cmp_pd(z, zero, _CMP_GT_OQ);
      if (_mm256_movemask_pd(valid) == 0) continue;
      const __m256d xx =
          _mm256_add_pd(_mm256_add_pd(_mm256_set1_pd(x), lane), half);
      __m256d p[3];
      for (int k = 0; k < 3; ++k) {
        const __m256d q =
            _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(m0[k], xx), r[k]), m2[k]);
        p[k] = _mm256_add_pd(_mm256_mul_pd(z, q), splat(c.t[k]));
      }
      const __m256d front = _mm256_cmp_pd(p[2], splat(1e-9), _CMP_GT_OQ);
      const __m256d u = _mm256_add_pd(
          _mm256_add_pd(
              _mm256_div_pd(_mm256_mul_pd(splat(c.camera1.fx), p[0]), p[2]),
              _mm256_div_pd(_mm256_mul_pd(splat(c.camera1.skew), p[1]), p[2])),
          splat(c.camera1.cx));
      const __m256d v = _mm256_add_pd(
          _mm256_div_pd(_mm256_mul_pd(splat(c.camera1.fy), p[1]), p[2]),
          splat(c.camera1.cy));
      const __m256d inside =
          _mm256_and_pd(_mm256_and_pd(_mm256_cmp_pd(u, zero, _CMP_GE_OQ),
                                      _mm256_cmp_pd(v, zero, _CMP_GE_OQ)),
                        _mm256_and_pd(_mm256_cmp_pd(u, w1, _CMP_LT_OQ),
                                      _mm256_cmp_pd(v, h1, _CMP_LT_OQ)));
      const __m256d keep = _mm256_and_pd(_mm256_and_pd(valid, front), inside);
      if (_mm256_movemask_pd(keep) == 0) continue;
      // Lanes that do not count read pixel 0 (discarded).
      const __m128i iu = _mm256_cvttpd_epi32(_mm256_and_pd(keep, u));
      const __m128i iv = _mm256_cvttpd_epi32(_mm256_and_pd(keep, v));
      const __m128i index = _mm_add_epi32(_mm_mullo_epi32(iv, stride1), iu);
      const __m256d z1 = _mm256_cvtps_pd(_mm_i32gather_ps(c.depth1, index, 4));
      const __m256d close =
          _mm256_cmp_pd(_mm256_andnot_pd(sign, _mm256_sub_pd(p[2], z1)),
                        _mm256_mul_pd(splat(c.tolerance), p[2]), _CMP_LE_OQ);
      const __m256d counted = _mm256_and_pd(
          keep, _mm256_and_pd(_mm256_cmp_pd(z1, zero, _CMP_GT_OQ), close));
      count += __builtin_popcount(_mm256_movemask_pd(counted));
    }
  }
  return count;
}

int PhotometricRowAvx2(const PhotometricRow& row) {
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
  const auto clamp01 = [&](__m256 v) {  // std::clamp(v, 0, 1), as SSE2 does
    const __m256 upper = _mm256_cmp_ps(one, v, _CMP_LT_OQ);
    v = _mm256_blendv_ps(v, one, upper);
    return _mm256_andnot_ps(_mm256_cmp_ps(v, zero, _CMP_LT_OQ), v);
  };
  // Of the 24 values of an 8-pixel block, value k has channel k % 3 and pixel
  // k / 3; register g holds values 8g .. 8g + 7.
  __m256 gain[3], bias[3];
  __m256i pixel_of[3];
  for (int g = 0; g < 3; ++g) {
    alignas(32) float gv[8], bv[8];
    alignas(32) int pv[8];
    for (int i = 0; i < 8; ++i) {
      gv[i] = row.gain[(8 * g + i) % 3];
      bv[i] = row.bias[(8 * g + i) % 3];
      pv[i] = (8 * g + i) / 3;
    }
    gain[g] = _mm256_load_ps(gv);
    bias[g] = _mm256_load_ps(bv);
    pixel_of[g] = _mm256_load_si256(reinterpret_cast<const __m256i*>(pv));
  }
  const __m256 vignetting = _mm256_set1_ps(row.vignetting);
  const __m256 inv_r2 = _mm256_set1_ps(row.inv_r2);
  const __m256 dy2 = _mm256_set1_ps(row.dy2);
  const __m256 sigma = _mm256_set1_ps(row.sigma);
  const __m256 table_size = _mm256_set1_ps(4096.0f);
  const int n = row.width / 8 * 8;
  for (int x = 0; x < n; x += 8) {
    const __m256 falloff = _mm256_sub_ps(
        one,
        _mm256_mul_ps(
            _mm256_mul_ps(vignetting,
                          _mm256_add_ps(_mm256_loadu_ps(row.dx2 + x), dy2)),
            inv_r2));
    __m256i q[3];
    for (int g = 0; g < 3; ++g) {
      const size_t value = 3 * static_cast<size_t>(x) + 8 * g;
      const __m256 f = _mm256_permutevar8x32_ps(falloff, pixel_of[g]);
      __m256 v = clamp01(_mm256_mul_ps(
          _mm256_add_ps(
              _mm256_mul_ps(gain[g], _mm256_loadu_ps(row.radiance + value)),
              bias[g]),
          f));
      if (row.lut) {
        const __m256 fl = _mm256_mul_ps(v, table_size);
        const __m256i i = _mm256_cvttps_epi32(fl);
        // lut[i] and lut[i + 1] by one 64-bit load per lane (AVX2 gathers
        // are slower on some CPUs).
        alignas(32) int32_t is[8];
        _mm256_store_si256(reinterpret_cast<__m256i*>(is), i);
        __m256 l0, l1;
        avx2_internal::LoadPairs8([&](int j) { return row.lut + is[j]; }, &l0,
                                  &l1);
        v = _mm256_add_ps(
            l0, _mm256_mul_ps(_mm256_sub_ps(fl, _mm256_cvtepi32_ps(i)),
                              _mm256_sub_ps(l1, l0)));
      }
      if (row.add_noise) {
        v = _mm256_add_ps(
            v, _mm256_mul_ps(sigma, _mm256_loadu_ps(row.noise + value)));
      }
      q[g] = _mm256_cvttps_epi32(
          _mm256_add_ps(_mm256_mul_ps(clamp01(v), _mm256_set1_ps(255.0f)),
                        _mm256_set1_ps(0.5f)));
    }
    // 24 values in [0, 255] to bytes in order: the packs work per 128-bit half,
    // the 64-bit permutes put the halves back in sequence.
    const __m256i q01 = _mm256_permute4x64_epi64(
        _mm256_packus_epi32(q[0], q[1]), _MM_SHUFFLE(3, 1, 2, 0));
    const __m256i q22 = _mm256_permute4x64_epi64(
        _mm256_packus_epi32(q[2], q[2]), _MM_SHUFFLE(3, 1, 2, 0));
    const __m256i bytes = _mm256_permute4x64_epi64(
        _mm256_packus_epi16(q01, q22), _MM_SHUFFLE(3, 1, 2, 0));
    uint8_t* out = row.out + 3 * static_cast<size_t>(x);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out),
                     _mm256_castsi256_si128(bytes));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(out + 16),
                     _mm256_extracti128_si256(bytes, 1));
  }
  return n;
}

}  // namespace synth_internal
}  // namespace regnet
