// Texture::SampleQuadPairAvx2: the texture filter (texture_lanes.h) for two
// quads in the eight lanes of AVX2 registers (lanes 0-3: quad0, 4-7: quad1).
// Only this file is compiled with -mavx2 (loaders/CMakeLists.txt), and
// Texture::SampleQuads calls it only where the CPU has AVX2. The file is built
// without FMA and with -ffp-contract=off, so no product and sum are fused and
// each lane does the SSE2 filter's operations (the recorded-pixel tests run
// both). The lane set lives in an unnamed namespace and the filter reads plain
// data (Quad, LevelTable), so no function compiled here can stand in for one
// that code on other CPUs calls.
#include <immintrin.h>

#include "loaders/synth/avx2_pairs.h"
#include "loaders/synth/texture_lanes.h"

namespace regnet {
namespace {

// SampleLanes' lane set for two quads in AVX2 registers.
struct Lanes8 {
  using F = __m256;
  using I = __m256i;
  static constexpr int kQuads = 2;
  static F Set1(float x) { return _mm256_set1_ps(x); }
  static I Set1I(int x) { return _mm256_set1_epi32(x); }
  static F Load(const Texture::Quad* const* q,
                const float (Texture::Quad::*field)[4]) {
    return _mm256_insertf128_ps(
        _mm256_castps128_ps256(_mm_load_ps(q[0]->*field)),
        _mm_load_ps(q[1]->*field), 1);
  }
  static void Store(Texture::QuadRgb* const* out,
                    float (Texture::QuadRgb::*field)[4], F v) {
    _mm_store_ps(out[0]->*field, _mm256_castps256_ps128(v));
    _mm_store_ps(out[1]->*field, _mm256_extractf128_ps(v, 1));
  }
  static I LoadI(const int* p) {
    return _mm256_load_si256(reinterpret_cast<const __m256i*>(p));
  }
  static void StoreI(int* p, I v) {
    _mm256_store_si256(reinterpret_cast<__m256i*>(p), v);
  }
  static F Add(F a, F b) { return _mm256_add_ps(a, b); }
  static F Sub(F a, F b) { return _mm256_sub_ps(a, b); }
  static F Mul(F a, F b) { return _mm256_mul_ps(a, b); }
  static F Div(F a, F b) { return _mm256_div_ps(a, b); }
  static F Min(F a, F b) { return _mm256_min_ps(a, b); }
  static F Max(F a, F b) { return _mm256_max_ps(a, b); }
  static F Sqrt(F a) { return _mm256_sqrt_ps(a); }
  static F And(F a, F b) { return _mm256_and_ps(a, b); }
  static F AndNot(F a, F b) { return _mm256_andnot_ps(a, b); }
  static F Xor(F a, F b) { return _mm256_xor_ps(a, b); }
  // Masks are whole lanes of ones or zeros, so a blend by their sign bits
  // picks what the and / or of the SSE2 set picks.
  static F Select(F m, F a, F b) { return _mm256_blendv_ps(b, a, m); }
  // Ordered comparisons: false for NaN, as SSE's cmplt / cmpgt / cmpge.
  static F Lt(F a, F b) { return _mm256_cmp_ps(a, b, _CMP_LT_OQ); }
  static F Gt(F a, F b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
  static F Ge(F a, F b) { return _mm256_cmp_ps(a, b, _CMP_GE_OQ); }
  static int MoveMask(F m) { return _mm256_movemask_ps(m); }
  static I AddI(I a, I b) { return _mm256_add_epi32(a, b); }
  static I SubI(I a, I b) { return _mm256_sub_epi32(a, b); }
  static I AndI(I a, I b) { return _mm256_and_si256(a, b); }
  static I OrI(I a, I b) { return _mm256_or_si256(a, b); }
  static I SelectI(I m, I a, I b) { return _mm256_blendv_epi8(b, a, m); }
  static I SrlI(I v, int n) { return _mm256_srli_epi32(v, n); }
  // One byte shuffle (index -1 writes a zero byte).
  static I Byte(I v, int k) {
    return _mm256_shuffle_epi8(
        v, _mm256_setr_epi8(k, -1, -1, -1, 4 + k, -1, -1, -1, 8 + k, -1, -1, -1,
                            12 + k, -1, -1, -1, k, -1, -1, -1, 4 + k, -1, -1,
                            -1, 8 + k, -1, -1, -1, 12 + k, -1, -1, -1));
  }
  static I SllI(I v, int n) { return _mm256_slli_epi32(v, n); }
  static I MulAdd16(I a, I b) { return _mm256_madd_epi16(a, b); }
  static I GtI(I a, I b) { return _mm256_cmpgt_epi32(a, b); }
  static I EqI(I a, I b) { return _mm256_cmpeq_epi32(a, b); }
  static F ToFloat(I v) { return _mm256_cvtepi32_ps(v); }
  static I Trunc(F v) { return _mm256_cvttps_epi32(v); }
  static I AsI(F v) { return _mm256_castps_si256(v); }
  static F AsF(I v) { return _mm256_castsi256_ps(v); }
  // Per lane one 64-bit load (texels x0 and x0 + 1), sorted into lanes as
  // the SSE2 set does.
  static void Texels(const uint32_t* const* texels, const int* index, I* left,
                     I* right) {
    F l, r;
    avx2_internal::LoadPairs8([&](int j) { return texels[j] + index[j]; }, &l,
                              &r);
    *left = _mm256_castps_si256(l);
    *right = _mm256_castps_si256(r);
  }
};

}  // namespace

void Texture::SampleQuadPairAvx2(const Quad& quad0, const Quad& quad1,
                                 int max_taps, QuadRgb* out0, QuadRgb* out1) {
  const Quad* const quads[2] = {&quad0, &quad1};
  QuadRgb* const outs[2] = {out0, out1};
  SampleLanes<Lanes8>(quads, max_taps, outs);
}

}  // namespace regnet
