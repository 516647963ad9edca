// The renderer's packet tracer and photometric rows over eight AVX2 lanes,
// and the co-visibility count in four double lanes. Only this file is compiled
// with -mavx2 (loaders/synth/CMakeLists.txt) and it runs only where the CPU
// has AVX2. No FMA and no contraction, so each lane does the float operations
// of the four-lane code and gives the same bits. The lane types
// (simd_lanes.h) are this file's own copies and the kernels read plain data,
// so no function compiled here can stand in for one that code on other CPUs
// calls.
#include <immintrin.h>

#include "loaders/synth/simd_lanes.h"
#include "loaders/synth/synth_kernels.h"

namespace regnet {
namespace synth_internal {

void TraceLanes8Avx2(const TraceShape* shapes, const int* candidates,
                     int num_candidates, const float* ray_a, const float* ray_b,
                     float* t, int* primitive, int* face) {
  TraceLanes<simd::F8>(shapes, candidates, num_candidates, ray_a, ray_b, t,
                       primitive, face);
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
  return PhotometricRowLanes<simd::F8>(row, 0);
}

}  // namespace synth_internal
}  // namespace regnet
