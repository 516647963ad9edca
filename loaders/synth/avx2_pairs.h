#pragma once
// Internal to the files compiled with -mavx2 (procedural_texture_avx2.cc,
// synth_avx2.cc); include it from no other file, so that its inline code is
// only ever AVX2 code called by AVX2 code.

#include <immintrin.h>

namespace regnet {
namespace avx2_internal {

// Eight pairs of adjacent 32-bit values by one 64-bit load each, pair j at
// at(j) (a pointer): lane j of `first` gets at(j)[0] and of `second` at(j)[1].
// Pairs 0, 1 and 4, 5 share register `low`, 2, 3 and 6, 7 `high`, and the
// in-lane shuffles sort them into lane order.
template <typename At>
inline void LoadPairs8(const At& at, __m256* first, __m256* second) {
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
  *first = _mm256_shuffle_ps(low, high, _MM_SHUFFLE(2, 0, 2, 0));
  *second = _mm256_shuffle_ps(low, high, _MM_SHUFFLE(3, 1, 3, 1));
}

}  // namespace avx2_internal
}  // namespace regnet
