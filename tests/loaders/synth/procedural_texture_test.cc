#include "loaders/synth/procedural_texture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "core/util/check.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

TEST(SynthRandom, IsDeterministicAndUniform) {
  SynthRandom a(7), b(7), c(8);
  double sum = 0.0;
  bool differs = false;
  for (int i = 0; i < 10000; ++i) {
    const double u = a.Uniform();
    EXPECT_EQ(u, b.Uniform());
    differs |= u != c.Uniform();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_TRUE(differs);
  EXPECT_NEAR(sum / 10000, 0.5, 0.02);
  EXPECT_NE(SynthRandom::Mix(1, 2), SynthRandom::Mix(2, 1));
}

TEST(Texture, MipLevelsAverageAndWrap) {
  ImageF checker(8, 8, 3);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x)
      for (int c = 0; c < 3; ++c)
        checker.at(x, y, c) = (x + y) % 2 ? 1.0f : 0.0f;
  const Texture texture(checker);
  EXPECT_EQ(texture.num_levels(), 4);
  // The 2x2 average of a one-texel checker is uniform grey.
  const ImageF level1 = texture.LevelImage(1);
  for (float v : level1.vector()) EXPECT_NEAR(v, 0.5f, 1.0f / 255);
  // Texel centres read back exactly, and addressing wraps.
  EXPECT_NEAR(texture.Lookup(1.5f, 0.5f, 0.0f)[0], 1.0f, 1e-6);
  EXPECT_NEAR(texture.Lookup(1.5f + 8.0f, 0.5f - 16.0f, 0.0f)[0], 1.0f, 1e-6);
  // A footprint of two texels selects level 1 (no aliasing of the checker).
  EXPECT_NEAR(texture.Sample(1.5f, 0.5f, 2.0f, 0.0f, 0.0f, 2.0f)[0], 0.5f,
              0.01f);
  // Anisotropic: 8 texels along x, 1 along y spreads taps along x, also grey.
  EXPECT_NEAR(texture.Sample(1.5f, 0.5f, 8.0f, 0.0f, 0.0f, 1.0f)[1], 0.5f,
              0.05f);
}

// The batched filter must reproduce Sample() bit for bit: the renderer's
// output (and so the bundled sample and the training data of the shipped
// models) depends on it. Lanes mix textures of different sizes, footprints from
// far below a texel to far beyond the coarsest level (level 0, blended levels,
// the last level, 1..16 taps), degenerate and huge derivatives, coordinates
// outside one period, and a batch length that is not a multiple of 4.
TEST(Texture, SampleBatchEqualsSampleBitForBit) {
  TextureBankOptions options;
  options.num_procedural = 6;
  options.procedural.size = 64;
  const TextureBank bank(5, options);
  ImageF odd(16, 4, 3, 0.25f);  // non-square, 5 levels
  odd.at(3, 1, 0) = 1.0f;
  const Texture small(odd);
  const Texture single(ImageF(1, 1, 3, 0.5f));  // one level: lod >= last
  const Texture* extra[] = {&small, &single};
  // Derivatives that hit the branches exactly: lod 0, integer lods (blend
  // weight 0 or 1), NaN, infinities, signed zeros.
  const float special[] = {0.0f,
                           -0.0f,
                           1.0f,
                           2.0f,
                           4.0f,
                           0.5f,
                           1e30f,
                           std::numeric_limits<float>::infinity(),
                           std::numeric_limits<float>::quiet_NaN(),
                           1e-40f};
  SynthRandom rng(9);
  std::vector<Texture::Request> requests;
  for (int i = 0; i < 20003; ++i) {
    Texture::Request r;
    const int k = rng.UniformInt(0, bank.size() + 1);
    r.texture = k < bank.size() ? &bank.Get(k) : extra[k - bank.size()];
    r.s = static_cast<float>(rng.Uniform(-300, 600));
    r.t = static_cast<float>(rng.Uniform(-300, 600));
    const double scale = std::exp(rng.Uniform(-6, 7));
    for (float* d : {&r.dsdx, &r.dtdx, &r.dsdy, &r.dtdy}) {
      *d = rng.Bernoulli(0.1) ? special[rng.UniformInt(0, 9)]
                              : static_cast<float>(rng.Uniform(-1, 1) * scale);
    }
    requests.push_back(r);
  }
  for (const int taps : {1, 2, 4, 16}) {
    // Short batches (spare lanes) as well as the whole list.
    for (const int n : {1, 2, 3, 5, static_cast<int>(requests.size())}) {
      std::vector<Eigen::Vector3f> batch(n);
      Texture::SampleBatch(requests.data(), n, taps, batch.data());
      int mismatches = 0;
      for (int i = 0; i < n; ++i) {
        const Texture::Request& r = requests[i];
        const Eigen::Vector3f one =
            r.texture->Sample(r.s, r.t, r.dsdx, r.dtdx, r.dsdy, r.dtdy, taps);
        if (std::memcmp(one.data(), batch[i].data(), sizeof(float) * 3) != 0)
          ++mismatches;
      }
      EXPECT_EQ(mismatches, 0) << "max taps " << taps << ", n " << n;
    }
  }
}

TEST(Texture, DegenerateFootprintGetsTheMostTapsNotBlack) {
  // A footprint with one zero axis has an unbounded anisotropy ratio: it must
  // take the most taps and filter at the major axis' level (the texture's
  // mean for a huge one), not overflow the tap count.
  ImageF rgb(32, 32, 3, 0.0f);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 32; ++x) {
      rgb.at(x, y, 0) = (x + y) % 2 ? 1.0f : 0.0f;  // mean 0.5
      rgb.at(x, y, 1) = 0.25f;
      rgb.at(x, y, 2) = 0.75f;
    }
  }
  const Texture texture(rgb);
  for (const float major : {1e4f, 1e30f}) {
    for (const bool along_y : {false, true}) {
      const Eigen::Vector3f c =
          along_y ? texture.Sample(3.3f, 7.1f, 0.0f, 0.0f, 0.0f, major, 4)
                  : texture.Sample(3.3f, 7.1f, major, 0.0f, 0.0f, 0.0f, 4);
      EXPECT_NEAR(c[0], 0.5f, 0.01f) << major << " " << along_y;
      EXPECT_NEAR(c[1], 64.0f / 255.0f, 1e-3f);
      EXPECT_NEAR(c[2], 191.0f / 255.0f, 1e-3f);
      Texture::Request r;
      r.texture = &texture;
      r.s = 3.3f;
      r.t = 7.1f;
      (along_y ? r.dtdy : r.dsdx) = major;
      Eigen::Vector3f batch;
      Texture::SampleBatch(&r, 1, 4, &batch);
      EXPECT_EQ(batch, c);
    }
  }
}

TEST(ProceduralTexture, EveryPatternIsDeterministicAndTextured) {
  ProceduralTextureOptions options;
  options.size = 64;
  for (int p = 0; p < static_cast<int>(ProceduralPattern::kNumPatterns); ++p) {
    const auto pattern = static_cast<ProceduralPattern>(p);
    const ImageF a = MakeProceduralTexture(11, pattern, options);
    const ImageF b = MakeProceduralTexture(11, pattern, options);
    EXPECT_EQ(a, b) << "pattern " << p;
    // Contrast: the standard deviation of the green channel is not negligible.
    double mean = 0, sq = 0;
    for (int i = 0; i < 64 * 64; ++i) mean += a.data()[3 * i + 1];
    mean /= 64 * 64;
    for (int i = 0; i < 64 * 64; ++i)
      sq += std::pow(a.data()[3 * i + 1] - mean, 2);
    EXPECT_GT(std::sqrt(sq / (64 * 64)), 0.01) << "pattern " << p;
    for (float v : a.vector()) {
      ASSERT_GE(v, 0.0f);
      ASSERT_LE(v, 1.0f);
    }
  }
}

TEST(ProceduralTexture, EveryPatternWorksAtTheSmallestSize) {
  // Size 8, the smallest the options allow: the fine detail fractal of about
  // a third of these seeds used to get a lattice period of 8 / 16 = 0 and
  // crash.
  ProceduralTextureOptions options;
  options.size = 8;
  options.Check();
  for (uint64_t seed = 0; seed < 24; ++seed) {
    for (int p = 0; p < static_cast<int>(ProceduralPattern::kNumPatterns);
         ++p) {
      const ImageF t = MakeProceduralTexture(
          seed, static_cast<ProceduralPattern>(p), options);
      ASSERT_EQ(t.width(), 8);
      ASSERT_EQ(t.height(), 8);
      for (float v : t.vector()) {
        ASSERT_TRUE(v >= 0.0f && v <= 1.0f)
            << "seed " << seed << " pattern " << p << ": texel " << v;
      }
    }
  }
}

TEST(TextureBank, ImageTexturesAreRgbAndSeamless) {
  const std::string dir = test::MakeTempDir("synth_textures");
  // OpenCV writes BGR: a pure-red image in BGR order is (0, 0, 255).
  cv::Mat red(20, 30, CV_8UC3, cv::Scalar(0, 0, 255));
  ASSERT_TRUE(cv::imwrite(dir + "/b_red.png", red));
  cv::Mat gradient(16, 16, CV_8UC3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      gradient.at<cv::Vec3b>(y, x) = cv::Vec3b(0, 16 * x, 0);
  ASSERT_TRUE(cv::imwrite(dir + "/a_gradient.png", gradient));
  const std::vector<ImageRgb8> images = LoadTextureImages(dir);
  ASSERT_EQ(images.size(), 2u);  // sorted by name: gradient first
  EXPECT_EQ(images[1].at(3, 3, 0), 255);
  EXPECT_EQ(images[1].at(3, 3, 2), 0);

  TextureBankOptions options;
  options.num_procedural = 2;
  options.image_dir = dir;
  options.image_size = 16;
  const TextureBank bank(1, options);
  ASSERT_EQ(bank.size(), 4);
  EXPECT_EQ(bank.num_images(), 2);
  const ImageF tex = bank.Get(3).LevelImage(0);
  EXPECT_EQ(tex.width(), 32);  // mirrored 2 x 16
  EXPECT_NEAR(tex.at(5, 5, 0), 1.0f, 1e-6);
  EXPECT_NEAR(tex.at(5, 5, 2), 0.0f, 1e-6);
  // Mirrored tile: column x and column 31 - x agree, so wrap-around has no
  // seam.
  const ImageF g = bank.Get(2).LevelImage(0);
  for (int x = 0; x < 32; ++x) EXPECT_EQ(g.at(x, 4, 1), g.at(31 - x, 4, 1));
  EXPECT_THROW(LoadTextureImages(dir + "/missing"), Error);
}

}  // namespace
}  // namespace regnet
