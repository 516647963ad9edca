#include "loaders/io/demon_codec.h"

#include <lz4.h>
#include <webp/decode.h>
#include <webp/encode.h>

#include <cmath>
#include <cstring>
#include <limits>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define REGNET_X86 1
#endif

#include "core/util/check.h"

namespace regnet {

uint16_t FloatToHalf(float value) {
  uint32_t x;
  std::memcpy(&x, &value, sizeof(x));
  const uint16_t sign = static_cast<uint16_t>((x >> 16) & 0x8000u);
  const uint32_t abs_x = x & 0x7fffffffu;
  if (abs_x >= 0x7f800000u) {  // inf or NaN (keep a quiet NaN payload bit)
    return sign | 0x7c00u |
           (abs_x > 0x7f800000u ? (0x200u | ((abs_x >> 13) & 0x3ffu)) : 0u);
  }
  // 65520 is halfway between the largest half (65504) and 2^16; the tie rounds
  // to the even neighbour, i.e. up to inf.
  if (abs_x >= 0x477ff000u) return sign | 0x7c00u;
  if (abs_x >= 0x38800000u) {  // a normal half (>= 2^-14)
    const uint32_t mantissa = abs_x & 0x7fffffu;
    const uint32_t exponent = (abs_x >> 23) - 127 + 15;
    uint32_t h = (exponent << 10) | (mantissa >> 13);
    const uint32_t rest = mantissa & 0x1fffu;
    // A carry out of the mantissa correctly increments the exponent.
    if (rest > 0x1000u || (rest == 0x1000u && (h & 1u))) ++h;
    return static_cast<uint16_t>(sign | h);
  }
  // Subnormal half (units of 2^-24) or zero. Below 2^-25 rounds to 0; exactly
  // 2^-25 is a tie that rounds to the even 0.
  if (abs_x < 0x33000000u) return sign;
  const int exponent = static_cast<int>(abs_x >> 23);  // 102..112
  const uint32_t mantissa = (abs_x & 0x7fffffu) | 0x800000u;
  const int shift = 126 - exponent;  // 14..24
  uint32_t h = mantissa >> shift;
  const uint32_t rest = mantissa & ((1u << shift) - 1u);
  const uint32_t halfway = 1u << (shift - 1);
  if (rest > halfway || (rest == halfway && (h & 1u))) ++h;
  return static_cast<uint16_t>(sign | h);
}

float HalfToFloat(uint16_t half) {
  const uint32_t sign = static_cast<uint32_t>(half & 0x8000u) << 16;
  const uint32_t exponent = (half >> 10) & 0x1fu;
  const uint32_t mantissa = half & 0x3ffu;
  uint32_t x;
  if (exponent == 0) {
    // Zero or subnormal: mantissa * 2^-24 is exact in float.
    const float magnitude = std::ldexp(static_cast<float>(mantissa), -24);
    return sign ? -magnitude : magnitude;
  } else if (exponent == 31) {
    x = sign | 0x7f800000u | (mantissa << 13);
  } else {
    x = sign | ((exponent + 112) << 23) | (mantissa << 13);
  }
  float value;
  std::memcpy(&value, &x, sizeof(value));
  return value;
}

ImageF DecodeLz4HalfDepth(const void* data, size_t size, int width, int height,
                          const std::string& context) {
  REGNET_CHECK(width > 0 && height > 0 && width <= 65535 && height <= 65535)
      << context << ": invalid depth extents " << height << " x " << width
      << " (expected [height width] with both in [1, 65535])";
  const size_t expected = static_cast<size_t>(width) * height * 2;
  REGNET_CHECK(expected <
                   static_cast<size_t>(std::numeric_limits<int>::max()) - 16 &&
               size < static_cast<size_t>(std::numeric_limits<int>::max()))
      << context << ": depth of " << height << " x " << width
      << " is too large";
  REGNET_CHECK(size > 0) << context << ": empty LZ4 block";
  // Little-endian float16 (as on x86 and ARM), decompressed in place; a few
  // spare bytes tell "decompresses to more than h*w*2" apart from corrupt.
  std::vector<uint16_t> halves(expected / 2 + 8);
  const int got = LZ4_decompress_safe(
      static_cast<const char*>(data), reinterpret_cast<char*>(halves.data()),
      static_cast<int>(size), static_cast<int>(2 * halves.size()));
  REGNET_CHECK(got >= 0) << context << ": corrupt LZ4 block of " << size
                         << " bytes (or it decompresses to more than h*w*2 = "
                         << expected << " bytes for extents " << height << " x "
                         << width << ")";
  REGNET_CHECK(static_cast<size_t>(got) == expected)
      << context << ": LZ4 block decompresses to " << got
      << " bytes, expected h*w*2 = " << expected << " for extents " << height
      << " x " << width;
  ImageF depth(width, height, 1);
  HalvesToDepth(halves.data(), depth.size(), depth.data());
  return depth;
}

namespace {

inline uint16_t DepthToHalf(float z) {
  return (std::isfinite(z) && z > 0.f) ? FloatToHalf(z) : 0;
}

inline float HalfToDepth(uint16_t h) {
  const float z = HalfToFloat(h);
  return (std::isfinite(z) && z > 0.f) ? z : 0.f;
}

}  // namespace

namespace internal {

#if defined(REGNET_X86) && (defined(__GNUC__) || defined(__clang__))
bool HasF16c() {
  // VEX-encoded instructions also need the OS to save the AVX state, which
  // the "avx" test includes.
  static const bool has =
      __builtin_cpu_supports("avx") && __builtin_cpu_supports("f16c");
  return has;
}

// Invalid depths are masked to +0 (half 0); vcvtps2ph with an explicit
// round-to-nearest-even immediate (MXCSR ignored) is IEEE rounding, which is
// what FloatToHalf computes, subnormal halves and overflow to inf included.
__attribute__((target("avx,f16c"))) void DepthToHalvesF16c(const float* depth,
                                                           size_t n,
                                                           uint16_t* halves) {
  const __m256 zero = _mm256_setzero_ps();
  const __m256 inf = _mm256_set1_ps(std::numeric_limits<float>::infinity());
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256 z = _mm256_loadu_ps(depth + i);
    // Ordered compares: NaN fails both.
    const __m256 valid = _mm256_and_ps(_mm256_cmp_ps(z, zero, _CMP_GT_OQ),
                                       _mm256_cmp_ps(z, inf, _CMP_LT_OQ));
    _mm_storeu_si128(
        reinterpret_cast<__m128i*>(halves + i),
        _mm256_cvtps_ph(_mm256_and_ps(z, valid), _MM_FROUND_TO_NEAREST_INT));
  }
  for (; i < n; ++i) halves[i] = DepthToHalf(depth[i]);
}

// vcvtph2ps is exact (subnormals, inf and NaN included); lanes that are not
// finite and > 0 are masked to +0.
__attribute__((target("avx,f16c"))) void HalvesToDepthF16c(
    const uint16_t* halves, size_t n, float* depth) {
  const __m256 zero = _mm256_setzero_ps();
  const __m256 inf = _mm256_set1_ps(std::numeric_limits<float>::infinity());
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256 z = _mm256_cvtph_ps(
        _mm_loadu_si128(reinterpret_cast<const __m128i*>(halves + i)));
    const __m256 valid = _mm256_and_ps(_mm256_cmp_ps(z, zero, _CMP_GT_OQ),
                                       _mm256_cmp_ps(z, inf, _CMP_LT_OQ));
    _mm256_storeu_ps(depth + i, _mm256_and_ps(z, valid));
  }
  for (; i < n; ++i) depth[i] = HalfToDepth(halves[i]);
}
#else
bool HasF16c() { return false; }
void DepthToHalvesF16c(const float* depth, size_t n, uint16_t* halves) {
  DepthToHalvesPortable(depth, n, halves);
}
void HalvesToDepthF16c(const uint16_t* halves, size_t n, float* depth) {
  HalvesToDepthPortable(halves, n, depth);
}
#endif

void HalvesToDepthPortable(const uint16_t* halves, size_t n, float* depth) {
  for (size_t i = 0; i < n; ++i) depth[i] = HalfToDepth(halves[i]);
}

#if defined(__SSE2__)
namespace {

// FloatToHalf of four lanes that are +0 or positive finite, branchless (after
// F. Giesen's float_to_half_fast3_rtne); each lane is at most 0x7c00.
inline __m128i PositiveToHalf4(__m128 z) {
  const __m128i x = _mm_castps_si128(z);
  // Subnormal halves and 0 (below 2^-14): adding 0.5 leaves the value in
  // units of 2^-24 in the low mantissa bits, rounded to nearest even by the
  // float addition itself.
  const __m128i subnormal =
      _mm_sub_epi32(_mm_castps_si128(_mm_add_ps(z, _mm_set1_ps(0.5f))),
                    _mm_set1_epi32(0x3f000000));
  // Normal halves: rebias the exponent and round the 13 dropped bits to
  // nearest even; a carry out of the mantissa increments the exponent, and
  // from [65520, 65536) reaches inf.
  const __m128i odd = _mm_and_si128(_mm_srli_epi32(x, 13), _mm_set1_epi32(1));
  const __m128i normal = _mm_srli_epi32(
      _mm_add_epi32(_mm_add_epi32(x, _mm_set1_epi32(-0x37fff001)), odd), 13);
  const __m128i is_normal = _mm_cmpgt_epi32(x, _mm_set1_epi32(0x387fffff));
  const __m128i is_inf = _mm_cmpgt_epi32(x, _mm_set1_epi32(0x477fffff));
  const __m128i h = _mm_or_si128(_mm_and_si128(is_normal, normal),
                                 _mm_andnot_si128(is_normal, subnormal));
  return _mm_or_si128(_mm_andnot_si128(is_inf, h),
                      _mm_and_si128(is_inf, _mm_set1_epi32(0x7c00)));
}

inline __m128 ValidDepth4(const float* p) {
  const __m128 z = _mm_loadu_ps(p);
  const __m128 valid = _mm_and_ps(
      _mm_cmpgt_ps(z, _mm_setzero_ps()),
      _mm_cmplt_ps(z, _mm_set1_ps(std::numeric_limits<float>::infinity())));
  return _mm_and_ps(z, valid);
}

}  // namespace
#endif

void DepthToHalvesPortable(const float* depth, size_t n, uint16_t* halves) {
  size_t i = 0;
#if defined(__SSE2__)
  for (; i + 8 <= n; i += 8) {
    // Lanes are at most 0x7c00, so the signed saturating pack is exact.
    _mm_storeu_si128(
        reinterpret_cast<__m128i*>(halves + i),
        _mm_packs_epi32(PositiveToHalf4(ValidDepth4(depth + i)),
                        PositiveToHalf4(ValidDepth4(depth + i + 4))));
  }
#endif
  for (; i < n; ++i) halves[i] = DepthToHalf(depth[i]);
}

}  // namespace internal

void HalvesToDepth(const uint16_t* halves, size_t n, float* depth) {
  if (internal::HasF16c()) {
    internal::HalvesToDepthF16c(halves, n, depth);
  } else {
    internal::HalvesToDepthPortable(halves, n, depth);
  }
}

void DepthToHalves(const float* depth, size_t n, uint16_t* halves) {
  if (internal::HasF16c()) {
    internal::DepthToHalvesF16c(depth, n, halves);
  } else {
    internal::DepthToHalvesPortable(depth, n, halves);
  }
}

std::vector<uint8_t> EncodeLz4HalfDepth(const ImageF& depth) {
  REGNET_CHECK(depth.channels() == 1 && !depth.empty())
      << "depth to encode must be a non-empty single-channel image";
  const size_t count = depth.size();
  REGNET_CHECK(count < static_cast<size_t>(LZ4_MAX_INPUT_SIZE) / 2)
      << "depth map of " << depth.width() << " x " << depth.height()
      << " is too large for one LZ4 block";
  const int src_size = static_cast<int>(count * 2);
  const int bound = LZ4_compressBound(src_size);
  // Per-thread scratch reused across calls: the encoder runs once per view,
  // and fresh buffers of this size cost a malloc, page faults and zeroing.
  thread_local std::vector<uint16_t> halves;
  thread_local std::vector<char> compressed;
  if (halves.size() < count) halves.resize(count);
  if (compressed.size() < static_cast<size_t>(bound)) compressed.resize(bound);
  DepthToHalves(depth.data(), count, halves.data());
  const int n =
      LZ4_compress_default(reinterpret_cast<const char*>(halves.data()),
                           compressed.data(), src_size, bound);
  REGNET_CHECK(n > 0) << "LZ4 compression of a " << depth.width() << " x "
                      << depth.height() << " depth map failed";
  return std::vector<uint8_t>(compressed.data(), compressed.data() + n);
}

WebpSize ReadWebpSize(const void* data, size_t size,
                      const std::string& context) {
  WebpSize s;
  REGNET_CHECK(size > 0 &&
               WebPGetInfo(static_cast<const uint8_t*>(data), size, &s.width,
                           &s.height) &&
               s.width > 0 && s.height > 0)
      << context << ": not a valid WebP image (" << size << " bytes)";
  return s;
}

ImageRgb8 DecodeWebp(const void* data, size_t size,
                     const std::string& context) {
  const auto* bytes = static_cast<const uint8_t*>(data);
  const WebpSize s = ReadWebpSize(data, size, context);
  const int width = s.width, height = s.height;
  ImageRgb8 image(width, height, 3);
  REGNET_CHECK(WebPDecodeRGBInto(bytes, size, image.data(), image.size(),
                                 width * 3) != nullptr)
      << context << ": corrupt WebP data (" << size << " bytes, header says "
      << width << " x " << height << ")";
  return image;
}

std::vector<uint8_t> EncodeWebp(const ImageRgb8& image, int quality,
                                bool lossless, int method) {
  REGNET_CHECK(image.channels() == 3 && !image.empty())
      << "WebP encoding needs a non-empty RGB8 image, got " << image.width()
      << "x" << image.height() << "x" << image.channels();
  REGNET_CHECK(image.width() <= WEBP_MAX_DIMENSION &&
               image.height() <= WEBP_MAX_DIMENSION)
      << "image of " << image.width() << " x " << image.height()
      << " exceeds WebP's limit of " << WEBP_MAX_DIMENSION;
  REGNET_CHECK(quality >= 0 && quality <= 100)
      << "WebP quality must be in [0, 100], got " << quality;
  REGNET_CHECK(method >= 0 && method <= 6)
      << "WebP method must be in [0, 6], got " << method;
  if (lossless) {
    uint8_t* encoded = nullptr;
    const size_t n =
        WebPEncodeLosslessRGB(image.data(), image.width(), image.height(),
                              image.width() * 3, &encoded);
    if (n == 0) {
      WebPFree(encoded);
      REGNET_THROW() << "WebP encoding of a " << image.width() << " x "
                     << image.height() << " image failed";
    }
    std::vector<uint8_t> out(encoded, encoded + n);
    WebPFree(encoded);
    return out;
  }
  // What WebPEncodeRGB does (default preset at `quality`), with the effort
  // chosen by the caller.
  WebPConfig config;
  REGNET_CHECK(WebPConfigPreset(&config, WEBP_PRESET_DEFAULT,
                                static_cast<float>(quality)))
      << "libwebp version mismatch";
  config.method = method;
  REGNET_CHECK(WebPValidateConfig(&config)) << "invalid WebP configuration";
  WebPPicture picture;
  REGNET_CHECK(WebPPictureInit(&picture)) << "libwebp version mismatch";
  picture.width = image.width();
  picture.height = image.height();
  WebPMemoryWriter writer;
  WebPMemoryWriterInit(&writer);
  picture.writer = WebPMemoryWrite;
  picture.custom_ptr = &writer;
  const bool ok =
      WebPPictureImportRGB(&picture, image.data(), image.width() * 3) &&
      WebPEncode(&config, &picture);
  WebPPictureFree(&picture);
  if (!ok) {
    WebPMemoryWriterClear(&writer);
    REGNET_THROW() << "WebP encoding of a " << image.width() << " x "
                   << image.height() << " image failed";
  }
  std::vector<uint8_t> out(writer.mem, writer.mem + writer.size);
  WebPMemoryWriterClear(&writer);
  return out;
}

}  // namespace regnet
