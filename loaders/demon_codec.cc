#include "loaders/demon_codec.h"

#include <lz4.h>
#include <webp/decode.h>
#include <webp/encode.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "core/check.h"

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
  // A few spare bytes tell "decompresses to more than h*w*2" apart from
  // corrupt.
  std::vector<char> raw(expected + 16);
  const int got =
      LZ4_decompress_safe(static_cast<const char*>(data), raw.data(),
                          static_cast<int>(size), static_cast<int>(raw.size()));
  REGNET_CHECK(got >= 0) << context << ": corrupt LZ4 block of " << size
                         << " bytes (or it decompresses to more than h*w*2 = "
                         << expected << " bytes for extents " << height << " x "
                         << width << ")";
  REGNET_CHECK(static_cast<size_t>(got) == expected)
      << context << ": LZ4 block decompresses to " << got
      << " bytes, expected h*w*2 = " << expected << " for extents " << height
      << " x " << width;
  ImageF depth(width, height, 1);
  float* out = depth.data();
  for (size_t i = 0; i < depth.size(); ++i) {
    uint16_t h;
    std::memcpy(&h, raw.data() + 2 * i, 2);  // little-endian, as on x86/ARM
    const float z = HalfToFloat(h);
    out[i] = (std::isfinite(z) && z > 0.f) ? z : 0.f;
  }
  return depth;
}

std::vector<uint8_t> EncodeLz4HalfDepth(const ImageF& depth) {
  REGNET_CHECK(depth.channels() == 1 && !depth.empty())
      << "depth to encode must be a non-empty single-channel image";
  std::vector<uint16_t> halves(depth.size());
  for (size_t i = 0; i < depth.size(); ++i) {
    const float z = depth.data()[i];
    halves[i] = (std::isfinite(z) && z > 0.f) ? FloatToHalf(z) : 0;
  }
  const int src_size = static_cast<int>(halves.size() * 2);
  std::vector<uint8_t> out(LZ4_compressBound(src_size));
  const int n =
      LZ4_compress_default(reinterpret_cast<const char*>(halves.data()),
                           reinterpret_cast<char*>(out.data()), src_size,
                           static_cast<int>(out.size()));
  REGNET_CHECK(n > 0) << "LZ4 compression of a " << depth.width() << " x "
                      << depth.height() << " depth map failed";
  out.resize(n);
  return out;
}

ImageRgb8 DecodeWebp(const void* data, size_t size,
                     const std::string& context) {
  const auto* bytes = static_cast<const uint8_t*>(data);
  int width = 0, height = 0;
  REGNET_CHECK(size > 0 && WebPGetInfo(bytes, size, &width, &height) &&
               width > 0 && height > 0)
      << context << ": not a valid WebP image (" << size << " bytes)";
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
