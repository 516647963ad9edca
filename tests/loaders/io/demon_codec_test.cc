#include "loaders/io/demon_codec.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "core/util/check.h"

namespace regnet {
namespace {

float Bits(uint32_t x) {
  float f;
  std::memcpy(&f, &x, 4);
  return f;
}

TEST(Float16, ExactValues) {
  EXPECT_EQ(FloatToHalf(0.f), 0x0000);
  EXPECT_EQ(FloatToHalf(-0.f), 0x8000);
  EXPECT_EQ(FloatToHalf(1.f), 0x3c00);
  EXPECT_EQ(FloatToHalf(-2.f), 0xc000);
  EXPECT_EQ(FloatToHalf(0.5f), 0x3800);
  EXPECT_EQ(FloatToHalf(65504.f), 0x7bff);  // largest half
  EXPECT_EQ(FloatToHalf(65519.f), 0x7bff);  // below the midpoint
  EXPECT_EQ(FloatToHalf(65520.f), 0x7c00);  // tie -> even = inf
  EXPECT_EQ(FloatToHalf(1e10f), 0x7c00);
  EXPECT_EQ(FloatToHalf(-1e10f), 0xfc00);
  EXPECT_EQ(FloatToHalf(std::ldexp(1.f, -14)), 0x0400);  // smallest normal
  EXPECT_EQ(FloatToHalf(std::ldexp(1.f, -24)), 0x0001);  // smallest subnormal
  EXPECT_EQ(FloatToHalf(std::ldexp(1.f, -25)), 0x0000);  // tie -> even 0
  EXPECT_EQ(FloatToHalf(std::ldexp(1.5f, -25)), 0x0001);
  EXPECT_EQ(FloatToHalf(std::ldexp(3.f, -25)), 0x0002);  // 1.5 ulp tie -> 2
  EXPECT_EQ(FloatToHalf(std::ldexp(1.f, -30)), 0x0000);
  EXPECT_EQ(FloatToHalf(std::numeric_limits<float>::infinity()), 0x7c00);
  EXPECT_EQ(FloatToHalf(-std::numeric_limits<float>::infinity()), 0xfc00);
  EXPECT_TRUE(std::isnan(HalfToFloat(FloatToHalf(std::nanf("")))));
  // Round to nearest even at the 11th mantissa bit: 1 + 2^-11 is a tie between
  // 1 (even) and 1 + 2^-10 (odd).
  EXPECT_EQ(FloatToHalf(1.f + std::ldexp(1.f, -11)), 0x3c00);
  EXPECT_EQ(FloatToHalf(1.f + 3 * std::ldexp(1.f, -11)), 0x3c02);
  EXPECT_EQ(FloatToHalf(1.f + std::ldexp(1.f, -11) + std::ldexp(1.f, -20)),
            0x3c01);
  // Mantissa carry into the exponent: just below 2 rounds up to 2.
  EXPECT_EQ(FloatToHalf(Bits(0x3fffffffu)), 0x4000);
}

TEST(Float16, EveryHalfRoundTrips) {
  for (uint32_t h = 0; h < 0x10000; ++h) {
    const float f = HalfToFloat(static_cast<uint16_t>(h));
    if (std::isnan(f)) {
      EXPECT_EQ((h & 0x7c00u), 0x7c00u);
      continue;
    }
    ASSERT_EQ(FloatToHalf(f), h) << "half 0x" << std::hex << h;
  }
  EXPECT_EQ(HalfToFloat(0x3555), 0.333251953125f);
  EXPECT_EQ(HalfToFloat(0x0001), std::ldexp(1.f, -24));
  EXPECT_EQ(HalfToFloat(0x7bff), 65504.f);
  EXPECT_TRUE(std::isinf(HalfToFloat(0x7c00)));
}

// The reference: the nearest half by exhaustive neighbour comparison in double,
// ties to the even mantissa.
uint16_t ReferenceHalf(float f) {
  const uint16_t guess = FloatToHalf(f);  // candidates around the guess
  uint16_t best = guess;
  double best_err = std::numeric_limits<double>::infinity();
  for (int d = -2; d <= 2; ++d) {
    const int c = static_cast<int>(guess & 0x7fffu) + d;
    if (c < 0 || c > 0x7c00) continue;
    const uint16_t cand = static_cast<uint16_t>((guess & 0x8000u) | c);
    const double v = HalfToFloat(cand);
    // Beyond the largest half, inf stands for "2^16" when rounding.
    const double value = std::isinf(v) ? std::copysign(65536.0, v) : v;
    const double err = std::abs(value - static_cast<double>(f));
    if (err < best_err || (err == best_err && (cand & 1u) == 0)) {
      best = cand;
      best_err = err;
    }
  }
  return best;
}

TEST(Float16, RandomFloatsRoundToNearestEven) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<uint32_t> bits(0x30000000u, 0x47ffffffu);
  for (int i = 0; i < 200000; ++i) {
    const float f = Bits(bits(rng) | ((i & 1) ? 0x80000000u : 0u));
    ASSERT_EQ(FloatToHalf(f), ReferenceHalf(f)) << f;
#ifdef __FLT16_MAX__
    const _Float16 hw = static_cast<_Float16>(f);
    uint16_t hw_bits;
    std::memcpy(&hw_bits, &hw, 2);
    ASSERT_EQ(FloatToHalf(f), hw_bits) << f;
#endif
  }
}

// What EncodeLz4HalfDepth must store for a depth.
uint16_t ExpectedDepthHalf(float z) {
  return (std::isfinite(z) && z > 0.f) ? FloatToHalf(z) : 0;
}

// Checks DepthToHalves and each of its paths against ExpectedDepthHalf, bit
// for bit.
void ExpectEveryPathMatches(const std::vector<float>& values) {
  using Path = void (*)(const float*, size_t, uint16_t*);
  std::vector<std::pair<const char*, Path>> paths = {
      {"dispatched", DepthToHalves},
      {"portable", internal::DepthToHalvesPortable}};
  if (internal::HasF16c()) {
    paths.emplace_back("f16c", internal::DepthToHalvesF16c);
  }
  std::vector<uint16_t> got(values.size());
  for (const auto& [name, path] : paths) {
    std::fill(got.begin(), got.end(), uint16_t{0xdead});
    path(values.data(), values.size(), got.data());
    for (size_t i = 0; i < values.size(); ++i) {
      uint32_t bits;
      std::memcpy(&bits, &values[i], 4);
      ASSERT_EQ(got[i], ExpectedDepthHalf(values[i]))
          << name << " path, float bits 0x" << std::hex << bits;
    }
  }
}

// Floats with bits within `radius` of `f`'s, with both signs.
void AddNeighbourhood(float f, int radius, std::vector<float>* out) {
  uint32_t bits;
  std::memcpy(&bits, &f, 4);
  for (int d = -radius; d <= radius; ++d) {
    const uint32_t b = bits + static_cast<uint32_t>(d);
    out->push_back(Bits(b));
    out->push_back(Bits(b ^ 0x80000000u));
  }
}

TEST(DepthToHalves, MatchesFloatToHalfAroundEveryHalfAndTie) {
  std::vector<float> values;
  // Every finite half, the midpoint (rounding tie) to the next one, including
  // 65520 between the largest half and inf, and their neighbourhoods; this
  // covers subnormal halves, the normal / subnormal boundary, mantissa carries
  // into the exponent and overflow to inf.
  for (uint32_t h = 0; h < 0x7c00; ++h) {
    const double lo = HalfToFloat(static_cast<uint16_t>(h));
    const double hi = h == 0x7bff ? 65536.0 : HalfToFloat(h + 1);
    AddNeighbourhood(static_cast<float>(lo), 40, &values);
    AddNeighbourhood(static_cast<float>((lo + hi) / 2), 40, &values);
  }
  // Float subnormals, far below the half range, and the invalid values.
  AddNeighbourhood(std::numeric_limits<float>::denorm_min(), 40, &values);
  AddNeighbourhood(std::numeric_limits<float>::min(), 40, &values);
  AddNeighbourhood(std::numeric_limits<float>::max(), 40, &values);
  AddNeighbourhood(std::numeric_limits<float>::infinity(), 40, &values);
  values.push_back(std::nanf(""));
  values.push_back(-std::nanf(""));
  ExpectEveryPathMatches(values);
}

TEST(DepthToHalves, MatchesFloatToHalfOnASweepAndRandomFloats) {
  std::vector<float> values;
  // A sweep over every bit pattern at a stride prime to the mantissa.
  for (uint64_t b = 0; b < (uint64_t{1} << 32); b += 4093) {
    values.push_back(Bits(static_cast<uint32_t>(b)));
  }
  std::mt19937 rng(11);
  std::uniform_int_distribution<uint32_t> any;
  std::uniform_int_distribution<uint32_t> in_range(0x33000000u, 0x47800000u);
  for (int i = 0; i < 2000000; ++i) {
    values.push_back(Bits(any(rng)));
    values.push_back(Bits(in_range(rng)));
  }
  ExpectEveryPathMatches(values);
}

TEST(DepthToHalves, EveryLengthAndAlignment) {
  // Vector bodies and scalar tails of every length up to a few vectors, from
  // unaligned starts.
  std::vector<float> values;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> depth(-1.f, 70000.f);
  for (int i = 0; i < 64; ++i) values.push_back(depth(rng));
  std::vector<uint16_t> got(values.size() + 1);  // + a guard
  for (size_t start = 0; start < 8; ++start) {
    for (size_t n = 0; start + n <= values.size(); ++n) {
      std::fill(got.begin(), got.end(), uint16_t{0xdead});
      DepthToHalves(values.data() + start, n, got.data());
      for (size_t i = 0; i < n; ++i) {
        ASSERT_EQ(got[i], ExpectedDepthHalf(values[start + i]))
            << "start " << start << " n " << n << " i " << i;
      }
      ASSERT_EQ(got[n], 0xdead) << "wrote past the end, n " << n;
    }
  }
}

// Every float bit pattern (a few seconds per path): run with
// --gtest_also_run_disabled_tests after changing the conversion.
TEST(DepthToHalves, DISABLED_MatchesFloatToHalfForEveryFloat) {
  constexpr size_t kChunk = size_t{1} << 20;
  std::vector<float> values(kChunk);
  for (uint64_t base = 0; base < (uint64_t{1} << 32); base += kChunk) {
    for (size_t i = 0; i < kChunk; ++i) {
      values[i] = Bits(static_cast<uint32_t>(base + i));
    }
    ExpectEveryPathMatches(values);
  }
}

ImageF MakeDepth(int w, int h) {
  ImageF depth(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) depth.at(x, y) = 0.5f + 0.01f * x + 0.1f * y;
  }
  return depth;
}

// Every float16 bit pattern, at every offset into the array (the vector
// loop and its tail): each path gives HalfToFloat of the valid ones, +0 for
// zero, negative, inf and NaN, bit for bit.
TEST(HalvesToDepth, EveryHalfOnEveryPath) {
  std::vector<uint16_t> halves(65536 + 7);
  for (size_t i = 0; i < halves.size(); ++i)
    halves[i] = static_cast<uint16_t>(i % 65536);
  using Path = void (*)(const uint16_t*, size_t, float*);
  std::vector<std::pair<const char*, Path>> paths = {
      {"dispatched", HalvesToDepth},
      {"portable", internal::HalvesToDepthPortable}};
  if (internal::HasF16c()) {
    paths.emplace_back("f16c", internal::HalvesToDepthF16c);
  }
  for (const auto& [name, path] : paths) {
    for (size_t offset : {0, 3}) {
      const size_t n = halves.size() - offset;
      std::vector<float> got(n, -1.f);
      path(halves.data() + offset, n, got.data());
      for (size_t i = 0; i < n; ++i) {
        const float f = HalfToFloat(halves[offset + i]);
        const float want = (std::isfinite(f) && f > 0.f) ? f : 0.f;
        uint32_t got_bits, want_bits;
        std::memcpy(&got_bits, &got[i], 4);
        std::memcpy(&want_bits, &want, 4);
        ASSERT_EQ(got_bits, want_bits)
            << name << " path, half 0x" << std::hex << halves[offset + i];
      }
    }
  }
}

TEST(Lz4HalfDepth, RoundTripsToHalfPrecision) {
  ImageF depth = MakeDepth(37, 23);
  depth.at(0, 0) = 0.f;
  depth.at(1, 0) = std::nanf("");
  depth.at(2, 0) = std::numeric_limits<float>::infinity();
  depth.at(3, 0) = -1.f;
  depth.at(4, 0) = 1e6f;  // beyond float16: inf, read back as invalid
  const std::vector<uint8_t> bytes = EncodeLz4HalfDepth(depth);
  const ImageF back =
      DecodeLz4HalfDepth(bytes.data(), bytes.size(), 37, 23, "t");
  ASSERT_EQ(back.width(), 37);
  ASSERT_EQ(back.height(), 23);
  for (int x = 0; x < 5; ++x) EXPECT_EQ(back.at(x, 0), 0.f) << x;
  for (int y = 0; y < 23; ++y) {
    for (int x = (y == 0 ? 5 : 0); x < 37; ++x) {
      EXPECT_EQ(back.at(x, y), HalfToFloat(FloatToHalf(depth.at(x, y))));
      EXPECT_NEAR(back.at(x, y), depth.at(x, y), depth.at(x, y) * 1e-3);
    }
  }
}

TEST(Lz4HalfDepth, SameBytesWhateverWasEncodedBefore) {
  // The encoder reuses per-thread buffers: a larger map encoded in between
  // must not change the bytes of a smaller one.
  ImageF small = MakeDepth(13, 7);
  small.at(2, 3) = -5.f;
  const std::vector<uint8_t> first = EncodeLz4HalfDepth(small);
  EncodeLz4HalfDepth(MakeDepth(300, 200));
  EXPECT_EQ(EncodeLz4HalfDepth(small), first);
  const ImageF back =
      DecodeLz4HalfDepth(first.data(), first.size(), 13, 7, "t");
  for (size_t i = 0; i < small.size(); ++i) {
    const float z = HalfToFloat(ExpectedDepthHalf(small.data()[i]));
    EXPECT_EQ(back.data()[i], std::isfinite(z) ? z : 0.f) << i;
  }
}

TEST(Lz4HalfDepth, NamesTheSizeMismatch) {
  const std::vector<uint8_t> bytes = EncodeLz4HalfDepth(MakeDepth(10, 8));
  try {
    DecodeLz4HalfDepth(bytes.data(), bytes.size(), 10, 9, "f.h5: v0/depth");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("f.h5: v0/depth"), std::string::npos) << msg;
    EXPECT_NE(msg.find("160 bytes, expected h*w*2 = 180"), std::string::npos)
        << msg;
  }
  // Larger than the extents.
  EXPECT_THROW(DecodeLz4HalfDepth(bytes.data(), bytes.size(), 4, 4, "t"),
               Error);
  // Truncated block.
  EXPECT_THROW(DecodeLz4HalfDepth(bytes.data(), bytes.size() / 2, 10, 8, "t"),
               Error);
  EXPECT_THROW(DecodeLz4HalfDepth(bytes.data(), 0, 10, 8, "t"), Error);
  EXPECT_THROW(DecodeLz4HalfDepth(bytes.data(), bytes.size(), 0, 8, "t"),
               Error);
}

ImageRgb8 MakeImage(int w, int h) {
  ImageRgb8 image(w, h, 3);
  std::mt19937 rng(3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      image.at(x, y, 0) = static_cast<uint8_t>(4 * x + (rng() & 7));
      image.at(x, y, 1) = static_cast<uint8_t>(5 * y);
      image.at(x, y, 2) = static_cast<uint8_t>(128 + ((x * y) & 63));
    }
  }
  return image;
}

TEST(Webp, LosslessIsBitIdentical) {
  const ImageRgb8 image = MakeImage(41, 29);
  const std::vector<uint8_t> bytes = EncodeWebp(image, 90, true);
  EXPECT_EQ(DecodeWebp(bytes.data(), bytes.size(), "t"), image);
}

TEST(Webp, LossyIsClose) {
  const ImageRgb8 image = MakeImage(64, 48);
  const std::vector<uint8_t> bytes = EncodeWebp(image, 90, false);
  const ImageRgb8 back = DecodeWebp(bytes.data(), bytes.size(), "t");
  ASSERT_EQ(back.width(), 64);
  ASSERT_EQ(back.height(), 48);
  double error = 0;
  for (size_t i = 0; i < image.size(); ++i) {
    error += std::abs(int(image.data()[i]) - int(back.data()[i]));
  }
  EXPECT_LT(error / image.size(), 10.0);
  EXPECT_NE(back, image);  // lossy really is lossy on this noisy image
}

TEST(Webp, CorruptDataThrows) {
  std::vector<uint8_t> bytes = EncodeWebp(MakeImage(32, 32), 90, false);
  EXPECT_THROW(DecodeWebp(bytes.data(), bytes.size() / 2, "t"), Error);
  std::vector<uint8_t> garbage(100, 0x42);
  try {
    DecodeWebp(garbage.data(), garbage.size(), "f.h5: v1/image");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("f.h5: v1/image: not a valid WebP"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(EncodeWebp(ImageRgb8(), 90, false), Error);
  EXPECT_THROW(EncodeWebp(MakeImage(4, 4), 101, false), Error);
}

}  // namespace
}  // namespace regnet
