#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/image.h"

namespace regnet {

// The encodings of DeMoN's HDF5 files (docs/DATA_FORMATS.md):
// depth as one raw LZ4 block (no header, no size prefix) of row-major IEEE
// float16, and images as WebP files. All functions throw regnet::Error on bad
// input; `context` (e.g. "file.h5: pair 'x': v0/depth") prefixes every message.

// IEEE 754 binary16 <-> binary32. FloatToHalf rounds to nearest, ties to even;
// values beyond the half range become +-inf, NaN stays NaN.
uint16_t FloatToHalf(float value);
float HalfToFloat(uint16_t half);

// The float16 EncodeLz4HalfDepth stores for each of `n` depths: FloatToHalf
// of a valid depth (finite and > 0), 0 for an invalid one. Uses F16C where the
// CPU has it; every path gives FloatToHalf's bits.
void DepthToHalves(const float* depth, size_t n, uint16_t* halves);

// The depth DecodeLz4HalfDepth reads from each of `n` float16: HalfToFloat
// where that is finite and > 0, else 0 (invalid). Uses F16C where the CPU has
// it; every path gives the same bits.
void HalvesToDepth(const uint16_t* halves, size_t n, float* depth);

namespace internal {
// The paths behind DepthToHalves and HalvesToDepth, for tests. The F16C ones
// may only be called where HasF16c().
bool HasF16c();
void DepthToHalvesF16c(const float* depth, size_t n, uint16_t* halves);
void DepthToHalvesPortable(const float* depth, size_t n, uint16_t* halves);
void HalvesToDepthF16c(const uint16_t* halves, size_t n, float* depth);
void HalvesToDepthPortable(const uint16_t* halves, size_t n, float* depth);
}  // namespace internal

// Decompresses a raw LZ4 block that must expand to exactly width * height * 2
// bytes of float16 and converts to camera depth: 0, negative, NaN and inf
// become 0 (invalid). Throws naming the expected and the actual decompressed
// size.
ImageF DecodeLz4HalfDepth(const void* data, size_t size, int width, int height,
                          const std::string& context);
// The inverse: invalid depth (<= 0, NaN, inf) is written as 0; depth above the
// float16 range (65504) becomes inf, which reads back as invalid.
std::vector<uint8_t> EncodeLz4HalfDepth(const ImageF& depth);

// Decodes a WebP file into RGB8 (alpha, if any, is dropped).
ImageRgb8 DecodeWebp(const void* data, size_t size, const std::string& context);
// The width and height a WebP file's header gives, without decoding it.
struct WebpSize {
  int width = 0;
  int height = 0;
};
WebpSize ReadWebpSize(const void* data, size_t size,
                      const std::string& context);
// Encodes RGB8 as WebP: lossy with `quality` in [0, 100], or lossless (the
// image then decodes bit-identically). `method` is libwebp's lossy effort in
// [0, 6] (4, the default, gives the bytes of WebPEncodeRGB); lossless
// encoding always uses libwebp's default effort.
std::vector<uint8_t> EncodeWebp(const ImageRgb8& image, int quality,
                                bool lossless, int method = 4);

}  // namespace regnet
