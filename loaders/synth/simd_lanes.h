#pragma once
// Internal to loaders/synth: the SIMD lane types of the renderer and the
// texture filter. Each algorithm is written once over a lane type and
// instantiated for every width; every lane does the same IEEE float
// operations whatever the width, so all widths give the same bits.
//
//   F4, M4, I4: four float, mask and int lanes in SSE2 registers. Without SSE2,
//       F4 and M4 are plain arrays with the same per-lane operations (Min / Max
//       keep SSE's operand order, so a NaN lane gives the same result); I4 and
//       the int operations exist only with SSE2.
//   F8, M8, I8: eight lanes in AVX2 registers, only in files built with -mavx2
//       (those files run only where the CPU has AVX2, cpu_dispatch.h).
//
// A float lane type F names its mask and int types (F::Mask, F::Int) and its
// width (F::kLanes). Masks hold whole lanes of ones or zeros.
//
// Everything here is in an unnamed namespace: each file gets its own copy,
// compiled for that file's instruction set, so no AVX2 function can stand in
// for an SSE2 one that code on other CPUs calls.

#include <cmath>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace regnet {
namespace simd {
namespace {

#if defined(__SSE2__)

struct M4 {
  __m128 v;
};
struct I4 {
  static I4 Set1(int x) { return {_mm_set1_epi32(x)}; }
  // Four ints from a 16-byte aligned address.
  static I4 Load(const int* p) {
    return {_mm_load_si128(reinterpret_cast<const __m128i*>(p))};
  }
  __m128i v;
};
struct F4 {
  using Mask = M4;
  using Int = I4;
  static constexpr int kLanes = 4;
  static F4 Set1(float x) { return {_mm_set1_ps(x)}; }
  static F4 Load(const float* p) { return {_mm_loadu_ps(p)}; }
  // Lanes 4k .. 4k + 3 from the 16-byte aligned blocks[k].
  static F4 LoadBlocks(const float* const* blocks) {
    return {_mm_load_ps(blocks[0])};
  }
  __m128 v;
};

inline void Store(float* p, F4 a) { _mm_storeu_ps(p, a.v); }
inline void StoreBlocks(float* const* blocks, F4 a) {
  _mm_store_ps(blocks[0], a.v);
}
inline F4 operator+(F4 a, F4 b) { return {_mm_add_ps(a.v, b.v)}; }
inline F4 operator-(F4 a, F4 b) { return {_mm_sub_ps(a.v, b.v)}; }
inline F4 operator*(F4 a, F4 b) { return {_mm_mul_ps(a.v, b.v)}; }
inline F4 operator/(F4 a, F4 b) { return {_mm_div_ps(a.v, b.v)}; }
// The sign bit flipped.
inline F4 operator-(F4 a) { return {_mm_xor_ps(a.v, _mm_set1_ps(-0.0f))}; }
// a < b ? a : b and a > b ? a : b.
inline F4 Min(F4 a, F4 b) { return {_mm_min_ps(a.v, b.v)}; }
inline F4 Max(F4 a, F4 b) { return {_mm_max_ps(a.v, b.v)}; }
inline F4 Sqrt(F4 a) { return {_mm_sqrt_ps(a.v)}; }
inline F4 Abs(F4 a) { return {_mm_andnot_ps(_mm_set1_ps(-0.0f), a.v)}; }
// Ordered comparisons: false for NaN.
inline M4 operator<(F4 a, F4 b) { return {_mm_cmplt_ps(a.v, b.v)}; }
inline M4 operator<=(F4 a, F4 b) { return {_mm_cmple_ps(a.v, b.v)}; }
inline M4 operator>(F4 a, F4 b) { return {_mm_cmpgt_ps(a.v, b.v)}; }
inline M4 operator>=(F4 a, F4 b) { return {_mm_cmpge_ps(a.v, b.v)}; }
inline M4 operator&(M4 a, M4 b) { return {_mm_and_ps(a.v, b.v)}; }
// b and not a.
inline M4 AndNot(M4 a, M4 b) { return {_mm_andnot_ps(a.v, b.v)}; }
inline F4 Select(M4 m, F4 a, F4 b) {
  return {_mm_or_ps(_mm_and_ps(m.v, a.v), _mm_andnot_ps(m.v, b.v))};
}
// a where the mask is set, +0 elsewhere; Drop: the other way round.
inline F4 Keep(M4 m, F4 a) { return {_mm_and_ps(m.v, a.v)}; }
inline F4 Drop(M4 m, F4 a) { return {_mm_andnot_ps(m.v, a.v)}; }
inline int Bits(M4 m) { return _mm_movemask_ps(m.v); }
// floor() for |x| < 2^31.
inline F4 Floor(F4 x) {
  const __m128 i = _mm_cvtepi32_ps(_mm_cvttps_epi32(x.v));
  return {_mm_sub_ps(i, _mm_and_ps(_mm_cmplt_ps(x.v, i), _mm_set1_ps(1.0f)))};
}

inline void Store(int* p, I4 a) {  // 16-byte aligned
  _mm_store_si128(reinterpret_cast<__m128i*>(p), a.v);
}
inline I4 operator+(I4 a, I4 b) { return {_mm_add_epi32(a.v, b.v)}; }
inline I4 operator-(I4 a, I4 b) { return {_mm_sub_epi32(a.v, b.v)}; }
inline I4 operator&(I4 a, I4 b) { return {_mm_and_si128(a.v, b.v)}; }
inline I4 operator|(I4 a, I4 b) { return {_mm_or_si128(a.v, b.v)}; }
// Logical shifts.
inline I4 operator>>(I4 a, int n) { return {_mm_srli_epi32(a.v, n)}; }
inline I4 operator<<(I4 a, int n) { return {_mm_slli_epi32(a.v, n)}; }
inline M4 operator>(I4 a, I4 b) {
  return {_mm_castsi128_ps(_mm_cmpgt_epi32(a.v, b.v))};
}
inline M4 operator==(I4 a, I4 b) {
  return {_mm_castsi128_ps(_mm_cmpeq_epi32(a.v, b.v))};
}
inline I4 Select(M4 m, I4 a, I4 b) {
  const __m128i mi = _mm_castps_si128(m.v);
  return {_mm_or_si128(_mm_and_si128(mi, a.v), _mm_andnot_si128(mi, b.v))};
}
// The sum of the products of the low and of the high 16-bit halves.
inline I4 MulAdd16(I4 a, I4 b) { return {_mm_madd_epi16(a.v, b.v)}; }
// Byte k of each lane, zero-extended.
inline I4 Byte(I4 a, int k) {
  return {_mm_and_si128(_mm_srli_epi32(a.v, 8 * k), _mm_set1_epi32(255))};
}
inline F4 ToFloat(I4 a) { return {_mm_cvtepi32_ps(a.v)}; }
// Toward zero.
inline I4 Trunc(F4 a) { return {_mm_cvttps_epi32(a.v)}; }
// Bit casts; a mask as ints is -1 where set, 0 elsewhere.
inline I4 BitsOf(F4 a) { return {_mm_castps_si128(a.v)}; }
inline I4 BitsOf(M4 m) { return {_mm_castps_si128(m.v)}; }
inline F4 FromBits(I4 a) { return {_mm_castsi128_ps(a.v)}; }

// Four pairs of adjacent 32-bit values by one 64-bit load each, pair j at
// at(j) (a pointer): lane j of `first` gets at(j)[0] and of `second`
// at(j)[1]. Two pairs share a register, then a shuffle sorts them by
// position.
template <typename At>
inline void LoadPairs(const At& at, F4* first, F4* second) {
  const auto pair = [&](int j) {
    return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(at(j)));
  };
  const __m128 lanes01 = _mm_castsi128_ps(_mm_unpacklo_epi64(pair(0), pair(1)));
  const __m128 lanes23 = _mm_castsi128_ps(_mm_unpacklo_epi64(pair(2), pair(3)));
  first->v = _mm_shuffle_ps(lanes01, lanes23, _MM_SHUFFLE(2, 0, 2, 0));
  second->v = _mm_shuffle_ps(lanes01, lanes23, _MM_SHUFFLE(3, 1, 3, 1));
}

// Of three registers of interleaved RGB values (register g holds values
// 4g .. 4g + 3 of four pixels), register g's lanes get a's lane of their
// pixel: pixels 0001, 1122 and 2333.
template <int g>
inline F4 SpreadToRgb(F4 a) {
  static_assert(g >= 0 && g < 3, "three registers");
  constexpr int kShuffle[3] = {0x40, 0xA5, 0xFE};
  return {_mm_shuffle_ps(a.v, a.v, kShuffle[g])};
}
// The 12 values of q[0..2] (each in [0, 255]) as bytes, in order.
inline void StoreBytes(uint8_t* out, const I4 q[3]) {
  alignas(16) int32_t values[12];
  for (int g = 0; g < 3; ++g) Store(values + 4 * g, q[g]);
  for (int k = 0; k < 12; ++k) out[k] = static_cast<uint8_t>(values[k]);
}

// The four bytes (RGBA8) of the texels a and b as float lanes.
inline void UnpackTexels(uint32_t a, uint32_t b, F4* fa, F4* fb) {
  const __m128i zero = _mm_setzero_si128();
  const __m128i bytes = _mm_unpacklo_epi8(
      _mm_set_epi32(0, 0, static_cast<int>(b), static_cast<int>(a)), zero);
  fa->v = _mm_cvtepi32_ps(_mm_unpacklo_epi16(bytes, zero));
  fb->v = _mm_cvtepi32_ps(_mm_unpackhi_epi16(bytes, zero));
}

#else  // no SSE2: float and mask lanes as arrays

struct M4 {
  bool v[4];
};
struct F4 {
  using Mask = M4;
  static constexpr int kLanes = 4;
  static F4 Set1(float x) { return {{x, x, x, x}}; }
  static F4 Load(const float* p) { return {{p[0], p[1], p[2], p[3]}}; }
  float v[4];
};

// Lane j of the result is op(a[j], b[j]) (Out: F4 or M4).
template <typename Out, typename Op>
inline Out Zip(F4 a, F4 b, Op op) {
  Out r;
  for (int j = 0; j < 4; ++j) r.v[j] = op(a.v[j], b.v[j]);
  return r;
}
inline void Store(float* p, F4 a) {
  for (int j = 0; j < 4; ++j) p[j] = a.v[j];
}
inline F4 operator+(F4 a, F4 b) {
  return Zip<F4>(a, b, [](float x, float y) { return x + y; });
}
inline F4 operator-(F4 a, F4 b) {
  return Zip<F4>(a, b, [](float x, float y) { return x - y; });
}
inline F4 operator*(F4 a, F4 b) {
  return Zip<F4>(a, b, [](float x, float y) { return x * y; });
}
inline F4 operator/(F4 a, F4 b) {
  return Zip<F4>(a, b, [](float x, float y) { return x / y; });
}
inline F4 Min(F4 a, F4 b) {
  return Zip<F4>(a, b, [](float x, float y) { return x < y ? x : y; });
}
inline F4 Max(F4 a, F4 b) {
  return Zip<F4>(a, b, [](float x, float y) { return x > y ? x : y; });
}
inline F4 Sqrt(F4 a) {
  for (float& x : a.v) x = std::sqrt(x);
  return a;
}
inline F4 Abs(F4 a) {
  for (float& x : a.v) x = std::abs(x);
  return a;
}
inline M4 operator<(F4 a, F4 b) {
  return Zip<M4>(a, b, [](float x, float y) { return x < y; });
}
inline M4 operator<=(F4 a, F4 b) {
  return Zip<M4>(a, b, [](float x, float y) { return x <= y; });
}
inline M4 operator>(F4 a, F4 b) {
  return Zip<M4>(a, b, [](float x, float y) { return x > y; });
}
inline M4 operator>=(F4 a, F4 b) {
  return Zip<M4>(a, b, [](float x, float y) { return x >= y; });
}
inline M4 operator&(M4 a, M4 b) {
  for (int j = 0; j < 4; ++j) a.v[j] = a.v[j] && b.v[j];
  return a;
}
inline F4 Select(M4 m, F4 a, F4 b) {
  for (int j = 0; j < 4; ++j) a.v[j] = m.v[j] ? a.v[j] : b.v[j];
  return a;
}
inline int Bits(M4 m) {
  return (m.v[0] ? 1 : 0) | (m.v[1] ? 2 : 0) | (m.v[2] ? 4 : 0) |
         (m.v[3] ? 8 : 0);
}
inline F4 Floor(F4 x) {
  for (float& v : x.v) {
    const float i = static_cast<float>(static_cast<int32_t>(v));
    v = i - (v < i ? 1.0f : 0.0f);
  }
  return x;
}

inline void UnpackTexels(uint32_t a, uint32_t b, F4* fa, F4* fb) {
  for (int c = 0; c < 4; ++c) {
    fa->v[c] = static_cast<float>((a >> (8 * c)) & 255);
    fb->v[c] = static_cast<float>((b >> (8 * c)) & 255);
  }
}

#endif  // __SSE2__

#if defined(__AVX2__)

struct M8 {
  __m256 v;
};
struct I8 {
  static I8 Set1(int x) { return {_mm256_set1_epi32(x)}; }
  // Eight ints from a 32-byte aligned address.
  static I8 Load(const int* p) {
    return {_mm256_load_si256(reinterpret_cast<const __m256i*>(p))};
  }
  __m256i v;
};
struct F8 {
  using Mask = M8;
  using Int = I8;
  static constexpr int kLanes = 8;
  static F8 Set1(float x) { return {_mm256_set1_ps(x)}; }
  static F8 Load(const float* p) { return {_mm256_loadu_ps(p)}; }
  // Lanes 4k .. 4k + 3 from the 16-byte aligned blocks[k].
  static F8 LoadBlocks(const float* const* blocks) {
    return {_mm256_insertf128_ps(_mm256_castps128_ps256(_mm_load_ps(blocks[0])),
                                 _mm_load_ps(blocks[1]), 1)};
  }
  __m256 v;
};

inline void Store(float* p, F8 a) { _mm256_storeu_ps(p, a.v); }
inline void StoreBlocks(float* const* blocks, F8 a) {
  _mm_store_ps(blocks[0], _mm256_castps256_ps128(a.v));
  _mm_store_ps(blocks[1], _mm256_extractf128_ps(a.v, 1));
}
inline F8 operator+(F8 a, F8 b) { return {_mm256_add_ps(a.v, b.v)}; }
inline F8 operator-(F8 a, F8 b) { return {_mm256_sub_ps(a.v, b.v)}; }
inline F8 operator*(F8 a, F8 b) { return {_mm256_mul_ps(a.v, b.v)}; }
inline F8 operator/(F8 a, F8 b) { return {_mm256_div_ps(a.v, b.v)}; }
inline F8 operator-(F8 a) {
  return {_mm256_xor_ps(a.v, _mm256_set1_ps(-0.0f))};
}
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
inline M8 AndNot(M8 a, M8 b) { return {_mm256_andnot_ps(a.v, b.v)}; }
// Masks are whole lanes, so a blend by their sign bits picks what the and /
// or of SSE2 picks.
inline F8 Select(M8 m, F8 a, F8 b) { return {_mm256_blendv_ps(b.v, a.v, m.v)}; }
inline F8 Keep(M8 m, F8 a) { return {_mm256_and_ps(m.v, a.v)}; }
inline F8 Drop(M8 m, F8 a) { return {_mm256_andnot_ps(m.v, a.v)}; }
inline int Bits(M8 m) { return _mm256_movemask_ps(m.v); }

inline void Store(int* p, I8 a) {  // 32-byte aligned
  _mm256_store_si256(reinterpret_cast<__m256i*>(p), a.v);
}
inline I8 operator+(I8 a, I8 b) { return {_mm256_add_epi32(a.v, b.v)}; }
inline I8 operator-(I8 a, I8 b) { return {_mm256_sub_epi32(a.v, b.v)}; }
inline I8 operator&(I8 a, I8 b) { return {_mm256_and_si256(a.v, b.v)}; }
inline I8 operator|(I8 a, I8 b) { return {_mm256_or_si256(a.v, b.v)}; }
inline I8 operator>>(I8 a, int n) { return {_mm256_srli_epi32(a.v, n)}; }
inline I8 operator<<(I8 a, int n) { return {_mm256_slli_epi32(a.v, n)}; }
inline M8 operator>(I8 a, I8 b) {
  return {_mm256_castsi256_ps(_mm256_cmpgt_epi32(a.v, b.v))};
}
inline M8 operator==(I8 a, I8 b) {
  return {_mm256_castsi256_ps(_mm256_cmpeq_epi32(a.v, b.v))};
}
inline I8 Select(M8 m, I8 a, I8 b) {
  return {_mm256_blendv_epi8(b.v, a.v, _mm256_castps_si256(m.v))};
}
inline I8 MulAdd16(I8 a, I8 b) { return {_mm256_madd_epi16(a.v, b.v)}; }
// One byte shuffle (index -1 writes a zero byte).
inline I8 Byte(I8 a, int k) {
  return {_mm256_shuffle_epi8(
      a.v, _mm256_setr_epi8(k, -1, -1, -1, 4 + k, -1, -1, -1, 8 + k, -1, -1, -1,
                            12 + k, -1, -1, -1, k, -1, -1, -1, 4 + k, -1, -1,
                            -1, 8 + k, -1, -1, -1, 12 + k, -1, -1, -1))};
}
inline F8 ToFloat(I8 a) { return {_mm256_cvtepi32_ps(a.v)}; }
inline I8 Trunc(F8 a) { return {_mm256_cvttps_epi32(a.v)}; }
inline I8 BitsOf(F8 a) { return {_mm256_castps_si256(a.v)}; }
inline I8 BitsOf(M8 m) { return {_mm256_castps_si256(m.v)}; }
inline F8 FromBits(I8 a) { return {_mm256_castsi256_ps(a.v)}; }

// Of three registers of interleaved RGB values (register g holds values
// 8g .. 8g + 7 of eight pixels), register g's lanes get a's lane of their
// pixel, (8g + i) / 3 for lane i.
template <int g>
inline F8 SpreadToRgb(F8 a) {
  static_assert(g >= 0 && g < 3, "three registers");
  constexpr int p = 8 * g;
  return {_mm256_permutevar8x32_ps(
      a.v,
      _mm256_setr_epi32(p / 3, (p + 1) / 3, (p + 2) / 3, (p + 3) / 3,
                        (p + 4) / 3, (p + 5) / 3, (p + 6) / 3, (p + 7) / 3))};
}
// The 24 values of q[0..2] (each in [0, 255]) as bytes, in order: the packs
// work per 128-bit half, the 64-bit permutes put the halves back in sequence.
inline void StoreBytes(uint8_t* out, const I8 q[3]) {
  const __m256i q01 = _mm256_permute4x64_epi64(
      _mm256_packus_epi32(q[0].v, q[1].v), _MM_SHUFFLE(3, 1, 2, 0));
  const __m256i q22 = _mm256_permute4x64_epi64(
      _mm256_packus_epi32(q[2].v, q[2].v), _MM_SHUFFLE(3, 1, 2, 0));
  const __m256i bytes = _mm256_permute4x64_epi64(_mm256_packus_epi16(q01, q22),
                                                 _MM_SHUFFLE(3, 1, 2, 0));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out),
                   _mm256_castsi256_si128(bytes));
  _mm_storel_epi64(reinterpret_cast<__m128i*>(out + 16),
                   _mm256_extracti128_si256(bytes, 1));
}

// Eight pairs of adjacent 32-bit values by one 64-bit load each, pair j at
// at(j) (a pointer): lane j of `first` gets at(j)[0] and of `second`
// at(j)[1]. Pairs 0, 1 and 4, 5 share register `low`, 2, 3 and 6, 7 `high`,
// and the in-lane shuffles sort them into lane order.
template <typename At>
inline void LoadPairs(const At& at, F8* first, F8* second) {
  const auto pair = [&](int j) {
    return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(at(j)));
  };
  const auto two = [&](int j) {
    return _mm_unpacklo_epi64(pair(j), pair(j + 1));
  };
  const __m256 low = _mm256_castsi256_ps(
      _mm256_inserti128_si256(_mm256_castsi128_si256(two(0)), two(4), 1));
  const __m256 high = _mm256_castsi256_ps(
      _mm256_inserti128_si256(_mm256_castsi128_si256(two(2)), two(6), 1));
  first->v = _mm256_shuffle_ps(low, high, _MM_SHUFFLE(2, 0, 2, 0));
  second->v = _mm256_shuffle_ps(low, high, _MM_SHUFFLE(3, 1, 3, 1));
}

#endif  // __AVX2__

}  // namespace
}  // namespace simd
}  // namespace regnet
