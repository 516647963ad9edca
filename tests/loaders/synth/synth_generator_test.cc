#include "loaders/synth/synth_generator.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/util/check.h"
#include "core/util/file_util.h"
#include "loaders/io/dataset.h"
#include "loaders/io/demon_codec.h"
#include "loaders/synth/synth_scene.h"
#include "tests/loaders/synth/synth_recorded_pixels.h"
#include "tests/loaders/synth/synth_test_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

using test::SmallBank;

// Bilinear sample of an RGB8 image at continuous (u, v) (pixel centres at
// +0.5).
bool SampleRgb(const ImageRgb8& image, double u, double v, double* rgb) {
  const double x = u - 0.5, y = v - 0.5;
  const int x0 = static_cast<int>(std::floor(x)),
            y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= image.width() || y0 + 1 >= image.height())
    return false;
  const double ax = x - x0, ay = y - y0;
  for (int c = 0; c < 3; ++c) {
    rgb[c] = (1 - ax) * (1 - ay) * image.at(x0, y0, c) +
             ax * (1 - ay) * image.at(x0 + 1, y0, c) +
             (1 - ax) * ay * image.at(x0, y0 + 1, c) +
             ax * ay * image.at(x0 + 1, y0 + 1, c);
  }
  return true;
}

// Mean absolute error (grey levels) of v1 warped into v0 over v0 pixels that
// are co-visible, away from depth / primitive boundaries in both views.
double WarpError(const ImagePair& pair, int* count) {
  const Frame& v0 = pair.v0;
  const Frame& v1 = pair.v1;
  const Rigid3d t = pair.cam1_from_cam0();
  const int w = v0.image.width(), h = v0.image.height();
  double sum = 0.0;
  *count = 0;
  auto smooth = [](const ImageF& d, int x, int y) {
    if (x < 1 || y < 1 || x + 1 >= d.width() || y + 1 >= d.height())
      return false;
    const float c = d.at(x, y);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (std::abs(d.at(x + dx, y + dy) - c) > 0.02f * c) return false;
    return true;
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!smooth(v0.depth, x, y)) continue;
      const double z = v0.depth.at(x, y);
      const Eigen::Vector3d p =
          t * v0.camera.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5), z);
      if (p.z() <= 0) continue;
      const Eigen::Vector2d uv = v1.camera.Project(p);
      const int x1 = static_cast<int>(uv.x()), y1 = static_cast<int>(uv.y());
      if (uv.x() < 0 || uv.y() < 0 || x1 >= w || y1 >= h) continue;
      if (!smooth(v1.depth, x1, y1)) continue;
      if (std::abs(v1.depth.at(x1, y1) - p.z()) > 0.01 * p.z())
        continue;  // occluded
      double rgb[3];
      if (!SampleRgb(v1.image, uv.x(), uv.y(), rgb)) continue;
      for (int c = 0; c < 3; ++c)
        sum += std::abs(rgb[c] - v0.image.at(x, y, c)) / 3.0;
      ++*count;
    }
  }
  return *count ? sum / *count : 1e9;
}

SynthOptions TestOptions(const std::string& motion, bool photometric) {
  SynthOptions options;
  options.width = 128;
  options.height = 96;
  options.motion = SynthMotionPreset::ByName(motion);
  options.textures = SmallBank();
  options.textures.procedural.size = 128;
  options.photometric.enabled = photometric;
  return options;
}

TEST(SynthGenerator, WarpingWithExactDepthAndPoseIsPhotoConsistent) {
  for (const char* motion : {"small", "demon"}) {
    const SynthGenerator generator(3, TestOptions(motion, false));
    for (int i = 0; i < 4; ++i) {
      const ImagePair pair = generator.Generate(i);
      int count = 0;
      const double error = WarpError(pair, &count);
      EXPECT_GT(count, 0.2 * 128 * 96) << motion << " pair " << i;
      // Residual from resampling and differently filtered texture lookups only.
      EXPECT_LT(error, std::string(motion) == "small" ? 2.5 : 5.0)
          << motion << " pair " << i;
    }
  }
}

TEST(SynthGenerator, PhotometricChangesBreakBrightnessConstancy) {
  const SynthGenerator plain(3, TestOptions("small", false));
  const SynthGenerator changed(3, TestOptions("small", true));
  double plain_error = 0, changed_error = 0;
  for (int i = 0; i < 3; ++i) {
    int count = 0;
    const ImagePair a = plain.Generate(i);
    const ImagePair b = changed.Generate(i);
    // Same geometry: the photometric switch does not change the random stream.
    EXPECT_EQ(a.v0.depth, b.v0.depth);
    EXPECT_NE(a.v0.image, b.v0.image);
    plain_error += WarpError(a, &count);
    changed_error += WarpError(b, &count);
  }
  EXPECT_GT(changed_error, 2.0 * plain_error);
}

TEST(SynthGenerator, OverlapCriterionHoldsAndMotionFollowsThePreset) {
  for (const char* motion : {"demon", "small"}) {
    SynthOptions options = TestOptions(motion, true);
    const SynthGenerator generator(5, options);
    double max_rotation = 0.0;
    for (int i = 0; i < 12; ++i) {
      SynthPairInfo info;
      const ImagePair pair = generator.Generate(i, &info);
      EXPECT_EQ(pair.name, SynthGenerator::PairName(i));
      // Recompute co-visibility independently of the generator's bookkeeping.
      const Rigid3d t = pair.cam1_from_cam0();
      int covisible = 0;
      for (int y = 0; y < 96; ++y) {
        for (int x = 0; x < 128; ++x) {
          const double z = pair.v0.depth.at(x, y);
          ASSERT_GT(z, 0.0);  // the room is closed: every ray hits something
          const Eigen::Vector3d p =
              t *
              pair.v0.camera.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5), z);
          if (p.z() <= 0) continue;
          const Eigen::Vector2d uv = pair.v1.camera.Project(p);
          if (uv.x() < 0 || uv.y() < 0 || uv.x() >= 128 || uv.y() >= 96)
            continue;
          const double z1 = pair.v1.depth.at(static_cast<int>(uv.x()),
                                             static_cast<int>(uv.y()));
          if (std::abs(z1 - p.z()) <= options.covisible_depth_tolerance * p.z())
            ++covisible;
        }
      }
      const double fraction = covisible / (128.0 * 96.0);
      EXPECT_GE(fraction, 0.4) << motion << " pair " << i;
      EXPECT_NEAR(fraction, info.covisible, 1e-9);
      const double rotation = RotationAngleDeg(t.rotation);
      EXPECT_LE(rotation, options.motion.max_rotation_deg + 1e-9);
      max_rotation = std::max(max_rotation, rotation);
      // Translation within the preset's fraction of v0's median depth.
      std::vector<float> d = pair.v0.depth.vector();
      std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
      EXPECT_LE(t.translation.norm(),
                options.motion.max_translation * d[d.size() / 2] * 1.15);
    }
    // The preset's range is used, not just tiny motions.
    EXPECT_GT(max_rotation, 0.3 * options.motion.max_rotation_deg) << motion;
  }
}

// CovisibleFraction's loop as first written (Eigen arithmetic, one pixel at a
// time): its fast paths must count the very same pixels.
double PlainCovisibleFraction(const Frame& v0, const Frame& v1,
                              double depth_tolerance) {
  const Rigid3d cam1_from_cam0 =
      v1.cam_from_world * v0.cam_from_world.Inverse();
  const Eigen::Matrix3d m = cam1_from_cam0.rotation * v0.camera.KInverse();
  const Eigen::Vector3d& t = cam1_from_cam0.translation;
  const PinholeCamera& c1 = v1.camera;
  int64_t covisible = 0;
  for (int y = 0; y < v0.depth.height(); ++y) {
    for (int x = 0; x < v0.depth.width(); ++x) {
      const double z = v0.depth.at(x, y);
      if (!(z > 0.0)) continue;
      const Eigen::Vector3d p =
          z * (m * Eigen::Vector3d(x + 0.5, y + 0.5, 1.0)) + t;
      if (p.z() <= 1e-9) continue;
      const double u = c1.fx * p.x() / p.z() + c1.skew * p.y() / p.z() + c1.cx;
      const double v = c1.fy * p.y() / p.z() + c1.cy;
      if (!(u >= 0.0 && v >= 0.0 && u < v1.depth.width() &&
            v < v1.depth.height()))
        continue;
      const float z1 = v1.depth.at(static_cast<int>(u), static_cast<int>(v));
      if (z1 > 0.0f && std::abs(p.z() - z1) <= depth_tolerance * p.z())
        ++covisible;
    }
  }
  return static_cast<double>(covisible) / static_cast<double>(v0.depth.size());
}

TEST(SynthGenerator, CovisibleFractionCountsThePixelsOfThePlainLoop) {
  SynthRandom rng(17);
  int64_t counted = 0;
  for (int trial = 0; trial < 300; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    // Odd widths leave columns past the last group of four.
    const int w = trial % 3 == 0 ? 37 : 64, h = trial % 3 == 0 ? 29 : 48;
    Frame v[2];
    for (Frame& f : v) {
      f.camera.fx = rng.Uniform(30.0, 80.0);
      f.camera.fy = f.camera.fx * rng.Uniform(0.9, 1.1);
      f.camera.cx = w * rng.Uniform(0.4, 0.6);
      f.camera.cy = h * rng.Uniform(0.4, 0.6);
      f.camera.skew = trial % 2 ? rng.Uniform(-3.0, 3.0) : 0.0;
      f.depth = ImageF(w, h, 1);
      // Smooth depth with holes, so that many pixels pass the depth test.
      const double base = rng.Uniform(1.0, 4.0);
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          f.depth.at(x, y) =
              rng.Bernoulli(0.1)
                  ? (rng.Bernoulli(0.5)
                         ? 0.0f
                         : std::numeric_limits<float>::quiet_NaN())
                  : static_cast<float>(base + 0.01 * x + 0.02 * y);
        }
      }
    }
    const Eigen::Vector3d axis = rng.UnitVector();
    v[1].cam_from_world.rotation =
        Eigen::AngleAxisd(rng.Uniform(0.0, 0.5), axis).toRotationMatrix();
    v[1].cam_from_world.translation =
        0.3 * rng.UnitVector() * rng.Uniform(0.0, 1.0);
    const double tolerance = trial % 4 == 0 ? 0.5 : 0.03;
    const double expected = PlainCovisibleFraction(v[0], v[1], tolerance);
    EXPECT_EQ(CovisibleFraction(v[0], v[1], tolerance), expected);
    counted += std::lround(expected * w * h);
  }
  EXPECT_GT(counted, 50000);  // the comparisons are not all of empty sets
}

TEST(SynthGenerator, PairsDependOnlyOnSeedAndIndex) {
  SynthOptions options = TestOptions("demon", true);
  options.width = 64;
  options.height = 48;
  const SynthGenerator a(9, options), b(9, options), c(10, options);
  const ImagePair a2 = a.Generate(2);
  b.Generate(5);  // other pairs and textures first must not matter
  const ImagePair b2 = b.Generate(2);
  EXPECT_EQ(a2.v0.image, b2.v0.image);
  EXPECT_EQ(a2.v1.image, b2.v1.image);
  EXPECT_EQ(a2.v1.depth, b2.v1.depth);
  EXPECT_NE(a2.v0.image, c.Generate(2).v0.image);
}

double Psnr(const ImageRgb8& a, const ImageRgb8& b) {
  double se = 0.0;
  for (size_t k = 0; k < a.size(); ++k) {
    const double e = static_cast<double>(a.data()[k]) - b.data()[k];
    se += e * e;
  }
  return 10.0 * std::log10(255.0 * 255.0 * a.size() / std::max(se, 1e-9));
}

TEST(SynthWriting, FastWebpMethodKeepsTheQuality) {
  // `regnet synth` writes with libwebp's fastest effort (method 0) at the
  // same quality 90: the decoded images must be as close to the rendered ones
  // as with the default effort (docs/BENCHMARKS.md, "Synthetic pairs").
  SynthOptions options = TestOptions("demon", true);
  options.width = 256;
  options.height = 192;
  const SynthGenerator generator(5, options);
  double psnr_fast = 0.0, psnr_default = 0.0;
  for (int i = 0; i < 3; ++i) {
    const ImageRgb8& image = generator.Generate(i).v0.image;
    const std::vector<uint8_t> fast = EncodeWebp(image, 90, false, 0);
    const std::vector<uint8_t> slow = EncodeWebp(image, 90, false, 4);
    EXPECT_NE(fast, slow);  // the option reaches libwebp
    psnr_fast += Psnr(image, DecodeWebp(fast.data(), fast.size(), "fast"));
    psnr_default += Psnr(image, DecodeWebp(slow.data(), slow.size(), "slow"));
  }
  psnr_fast /= 3;
  psnr_default /= 3;
  EXPECT_GT(psnr_fast, 30.0);
  EXPECT_NEAR(psnr_fast, psnr_default, 0.5);
  EXPECT_THROW(EncodeWebp(generator.Generate(0).v0.image, 90, false, 7), Error);
}

TEST(SynthWriting, EncodedPairsInsertedInOrderGiveTheBytesOfWrite) {
  // `regnet synth` compresses pairs on the worker threads (Encode, in any
  // order) and inserts them in index order (WriteEncoded): the file must be
  // byte-identical to plain Write calls in index order.
  const std::string dir = test::MakeTempDir("synth_writer");
  SynthOptions options = TestOptions("small", true);
  options.width = 64;
  options.height = 48;
  const SynthGenerator generator(6, options);
  std::vector<ImagePair> pairs;
  for (int i = 0; i < 4; ++i) pairs.push_back(generator.Generate(i));
  WriteOptions write_options;
  write_options.webp_method = 0;
  {
    auto writer = CreatePairWriter(dir + "/plain.h5", write_options);
    for (const ImagePair& pair : pairs) writer->Write(pair);
    writer->Commit();
  }
  for (const char* name : {"/two_phase.h5", "/two_phase_dir"}) {
    auto writer = CreatePairWriter(dir + name, write_options);
    std::vector<std::unique_ptr<PairWriter::Encoded>> encoded(pairs.size());
    for (int i = static_cast<int>(pairs.size()) - 1; i >= 0; --i) {
      encoded[i] = writer->Encode(pairs[i]);
    }
    for (auto& e : encoded) writer->WriteEncoded(std::move(e));
    writer->Commit();
  }
  EXPECT_TRUE(ReadFile(dir + "/plain.h5") == ReadFile(dir + "/two_phase.h5"));
  const auto read = OpenDataset(dir + "/two_phase_dir");
  ASSERT_EQ(read->NumPairs(), pairs.size());
  EXPECT_EQ(read->ReadPair(3).v1.image, pairs[3].v1.image);  // PNG: lossless
  // An encoded pair belongs to the writer that made it.
  auto a = CreatePairWriter(dir + "/a.h5", write_options);
  auto b = CreatePairWriter(dir + "/b_dir", write_options);
  EXPECT_THROW(a->WriteEncoded(b->Encode(pairs[0])), Error);
  EXPECT_THROW(b->WriteEncoded(a->Encode(pairs[0])), Error);
}

// FNV-1a 64 of every image and depth byte of the first pairs of four runs
// (tests/loaders/synth_recorded_pixels.h): the generator must keep rendering
// exactly these pixels (see the next test for why).
TEST(SynthGenerator, RendersTheRecordedPixels) {
  if (!LibmMatchesTheRecording()) GTEST_SKIP() << kOtherLibm;
  for (const RecordedRun& run : kRecordedRuns) {
    EXPECT_EQ(HashOfRun(run), run.hash) << "seed " << run.seed;
  }
}

// The bundled sample (samples/README.md) was made by `regnet synth` with seeds
// 1 and 2: the generator must still render exactly those pairs, so the sample
// stays what `regnet synth` makes (a renderer change that moves pixels re-makes
// it and re-records the hashes; the shipped models name the generator version
// they were trained with, samples/models/README.md).
// Images are compared after the same WebP encoding (method 4, quality 90) and
// decoding; depth after the float16 rounding of the file.
TEST(SynthGenerator, ReproducesTheBundledSample) {
  if (!LibmMatchesTheRecording()) GTEST_SKIP() << kOtherLibm;
  struct Sample {
    const char* file;
    uint64_t seed;
    int width, height;
    std::vector<int> pairs;
  };
  const Sample samples[] = {
      {"sample_256x192.h5", 1, 256, 192, {0, 1, 17, 63}},
      {"sample_640x480.h5", 2, 640, 480, {0, 5}},
  };
  for (const Sample& sample : samples) {
    const std::string path =
        std::string(REGNET_SOURCE_DIR) + "/samples/data/" + sample.file;
    SCOPED_TRACE(path);
    const std::unique_ptr<PairDataset> stored = OpenDataset(path);
    SynthOptions options;
    options.width = sample.width;
    options.height = sample.height;
    const SynthGenerator generator(sample.seed, options);
    for (const int index : sample.pairs) {
      SCOPED_TRACE("pair " + std::to_string(index));
      const ImagePair made = generator.Generate(index);
      const ImagePair read = stored->ReadPair(index);
      EXPECT_EQ(read.name, made.name);
      for (const auto& [m, r] :
           {std::pair<const Frame*, const Frame*>{&made.v0, &read.v0},
            {&made.v1, &read.v1}}) {
        const std::vector<uint8_t> webp = EncodeWebp(m->image, 90, false, 4);
        EXPECT_EQ(DecodeWebp(webp.data(), webp.size(), "made"), r->image);
        ASSERT_EQ(m->depth.size(), r->depth.size());
        int depth_mismatches = 0;
        for (size_t k = 0; k < m->depth.size(); ++k) {
          const float z = m->depth.data()[k];
          const float expected = z > 0.0f ? HalfToFloat(FloatToHalf(z)) : 0.0f;
          if (expected != r->depth.data()[k]) ++depth_mismatches;
        }
        EXPECT_EQ(depth_mismatches, 0);
        EXPECT_EQ(m->camera.fx, r->camera.fx);
        EXPECT_TRUE(m->cam_from_world.rotation.isApprox(
            r->cam_from_world.rotation, 1e-12));
      }
    }
  }
}

}  // namespace
}  // namespace regnet
