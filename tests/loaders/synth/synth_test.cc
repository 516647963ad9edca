#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "core/util/file_util.h"
#include "core/util/fnv1a.h"
#include "loaders/io/dataset.h"
#include "loaders/io/demon_codec.h"
#include "loaders/synth/procedural_texture.h"
#include "loaders/synth/synth_generator.h"
#include "loaders/synth/synth_renderer.h"
#include "loaders/synth/synth_scene.h"
#include "tests/loaders/synth/synth_recorded_pixels.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

TextureBankOptions SmallBank() {
  TextureBankOptions options;
  options.num_procedural = 8;
  options.procedural.size = 64;
  return options;
}

// A 64x48 camera with a focal length of 60 pixels.
PinholeCamera Camera64x48() {
  PinholeCamera camera;
  camera.fx = camera.fy = 60.0;
  camera.cx = 32.0;
  camera.cy = 24.0;
  return camera;
}

// The default synthetic camera (SynthOptions::focal_fraction) at 96x72.
PinholeCamera Camera96x72() {
  PinholeCamera camera;
  camera.fx = camera.fy = 0.89115971 * 96;
  camera.cx = 48.0;
  camera.cy = 36.0;
  return camera;
}

// A bare room: the camera sees only its six faces.
SynthScene RoomScene(const TextureBank& bank) {
  SynthScene scene;
  SynthPrimitive room;
  room.shape = SynthShape::kRoom;
  room.half_size = Eigen::Vector3d(3.0, 1.5, 4.0);
  room.material = 0;
  scene.primitives.push_back(room);
  for (int f = 0; f < 6; ++f) {
    SynthMaterial m;
    m.texture = f % bank.size();
    m.texels_per_unit = 40.0f;
    scene.materials.push_back(m);
  }
  return scene;
}

// Reference ray-plane intersection: camera-z depth of the ray through pixel
// centre (x + 0.5, y + 0.5) hitting the plane {X : n . X = c} (world frame).
double AnalyticPlaneDepth(const PinholeCamera& camera,
                          const Rigid3d& cam_from_world, int x, int y,
                          const Eigen::Vector3d& n, double c) {
  const Eigen::Vector3d ray_cam =
      camera.KInverse() * Eigen::Vector3d(x + 0.5, y + 0.5, 1.0);
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  const Eigen::Vector3d origin = world_from_cam.translation;
  const Eigen::Vector3d dir = world_from_cam.rotation * ray_cam;
  const double s = (c - n.dot(origin)) / n.dot(dir);
  return s * ray_cam.z();  // ray_cam.z() == 1: s is the camera z
}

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

TEST(SynthRenderer, DepthMatchesAnalyticRayPlaneIntersection) {
  const TextureBank bank(1, SmallBank());
  const SynthScene scene = RoomScene(bank);
  const SynthRenderer renderer(scene, bank);
  // With and without skew (rays are then formed per pixel, not per column).
  for (const double skew : {0.0, 6.0}) {
    SCOPED_TRACE("skew " + std::to_string(skew));
    PinholeCamera camera;
    camera.fx = camera.fy = 70.0;
    camera.cx = 40.0;
    camera.cy = 30.0;
    camera.skew = skew;
    const Rigid3d pose = LookAt(Eigen::Vector3d(0.5, -0.2, 0.3),
                                Eigen::Vector3d(2.0, 0.4, 3.0), 0.2);
    Image<uint16_t> ids;
    const Frame frame = renderer.Render(camera, pose, 80, 60,
                                        PhotometricParams::Identity(), &ids);
    const Eigen::Vector3d& h = scene.primitives[0].half_size;
    int checked = 0;
    for (int y = 0; y < 60; ++y) {
      for (int x = 0; x < 80; ++x) {
        const int face = ids.at(x, y) % 8;
        ASSERT_EQ(ids.at(x, y) / 8, 0);
        const int axis = face / 2;
        const double sign = face % 2 ? 1.0 : -1.0;
        const double expected = AnalyticPlaneDepth(
            camera, pose, x, y, Eigen::Vector3d::Unit(axis), sign * h[axis]);
        ASSERT_GT(expected, 0.0);
        EXPECT_NEAR(frame.depth.at(x, y), expected, 1e-5 * expected)
            << x << "," << y;
        ++checked;
      }
    }
    EXPECT_EQ(checked, 80 * 60);
    // RenderDepth agrees with Render.
    EXPECT_EQ(renderer.RenderDepth(camera, pose, 80, 60), frame.depth);
  }
}

TEST(SynthRenderer, PlaneObjectDepthIsExact) {
  const TextureBank bank(1, SmallBank());
  SynthScene scene = RoomScene(bank);
  SynthPrimitive plane;
  plane.shape = SynthShape::kPlane;
  plane.center = Eigen::Vector3d(0.0, 0.0, 2.0);
  // Tilted: local z (the normal) leans towards x.
  plane.world_from_local =
      Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()).toRotationMatrix();
  plane.half_size = Eigen::Vector3d(0.8, 0.6, 0.0);
  plane.material = 0;
  scene.primitives.push_back(plane);
  const SynthRenderer renderer(scene, bank);
  const PinholeCamera camera = Camera64x48();
  const Rigid3d pose = LookAt(Eigen::Vector3d(0.2, 0.1, -0.5),
                              Eigen::Vector3d(0.0, 0.0, 2.0), 0.0);
  Image<uint16_t> ids;
  const Frame frame = renderer.Render(camera, pose, 64, 48,
                                      PhotometricParams::Identity(), &ids);
  const Eigen::Vector3d n = plane.world_from_local.col(2);
  int on_plane = 0;
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      if (ids.at(x, y) / 8 != 1) continue;
      const double expected =
          AnalyticPlaneDepth(camera, pose, x, y, n, n.dot(plane.center));
      EXPECT_NEAR(frame.depth.at(x, y), expected, 1e-5 * expected);
      ++on_plane;
    }
  }
  EXPECT_GT(on_plane, 300);
}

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

TEST(SynthRenderer, TileCullingAndPacketsDoNotChangeTheView) {
  // Per-tile object lists and the grouping of rays into packets of four are
  // pure speed-ups: a render whose single tile lists every object on screen,
  // and renders whose tiles split rows into other packets (a side of 5 or 3
  // leaves packets of 1 to 3 rays), must be identical, bit for bit.
  const TextureBank bank(4, SmallBank());
  SynthSceneOptions scene_options;
  scene_options.min_objects = 8;
  scene_options.max_objects = 10;
  SynthRenderOptions one_tile;
  one_tile.tile_size = 1 << 20;
  const PinholeCamera camera = Camera96x72();
  int compared = 0, object_pixels = 0;
  for (uint64_t seed = 0; seed < 6; ++seed) {
    SynthRandom rng(seed);
    const SynthScene scene = SampleSynthScene(scene_options, bank, rng);
    const SynthRenderer tiled(scene, bank);
    const SynthRenderer untiled(scene, bank, one_tile);
    for (const int side : {5, 3}) {
      SynthRenderOptions odd_tiles;
      odd_tiles.tile_size = side;
      const SynthRenderer odd(scene, bank, odd_tiles);
      Rigid3d odd_pose;
      SynthRandom pose_rng(seed + 100);
      if (!SampleFirstCamera(scene, SynthMotionPreset::Demon(), pose_rng,
                             &odd_pose))
        continue;
      Image<uint16_t> ids_a, ids_b;
      const Frame a = tiled.Render(camera, odd_pose, 96, 72,
                                   PhotometricParams::Identity(), &ids_a);
      const Frame b = odd.Render(camera, odd_pose, 96, 72,
                                 PhotometricParams::Identity(), &ids_b);
      EXPECT_EQ(a.image, b.image) << "scene " << seed << " tiles " << side;
      EXPECT_EQ(a.depth, b.depth) << "scene " << seed << " tiles " << side;
      EXPECT_EQ(ids_a, ids_b) << "scene " << seed << " tiles " << side;
    }
    Rigid3d pose;
    if (!SampleFirstCamera(scene, SynthMotionPreset::Demon(), rng, &pose))
      continue;
    const PhotometricParams photometric =
        PhotometricParams::Sample(PhotometricOptions(), rng);
    Image<uint16_t> ids_a, ids_b;
    const Frame a = tiled.Render(camera, pose, 96, 72, photometric, &ids_a);
    const Frame b = untiled.Render(camera, pose, 96, 72, photometric, &ids_b);
    EXPECT_EQ(a.image, b.image) << "scene " << seed;
    EXPECT_EQ(a.depth, b.depth) << "scene " << seed;
    EXPECT_EQ(ids_a, ids_b) << "scene " << seed;
    EXPECT_EQ(tiled.RenderDepth(camera, pose, 24, 18),
              untiled.RenderDepth(camera, pose, 24, 18));
    for (size_t k = 0; k < ids_a.size(); ++k) {
      object_pixels += ids_a.data()[k] != 0xFFFF && ids_a.data()[k] >= 8;
    }
    ++compared;
  }
  EXPECT_GE(compared, 4);
  EXPECT_GT(object_pixels, 1000);  // the objects were actually in view
}

TEST(SynthRenderer, DepthIsTheNearestOfAllPrimitives) {
  // Whatever culling and early exits the ray caster uses, the depth of a full
  // scene must equal, bit for bit, the minimum over scenes holding the room
  // and one object each (no interaction between objects there).
  const TextureBank bank(4, SmallBank());
  SynthSceneOptions scene_options;
  scene_options.min_objects = 8;
  scene_options.max_objects = 14;
  const PinholeCamera camera = Camera96x72();
  int compared = 0, occluded = 0;
  for (uint64_t seed = 10; seed < 50; ++seed) {
    SynthRandom rng(seed);
    const SynthScene scene = SampleSynthScene(scene_options, bank, rng);
    Rigid3d pose;
    if (!SampleFirstCamera(scene, SynthMotionPreset::Demon(), rng, &pose))
      continue;
    const ImageF depth =
        SynthRenderer(scene, bank).RenderDepth(camera, pose, 96, 72);
    SynthScene room_only = scene;
    room_only.primitives = {scene.primitives[0]};
    const ImageF room =
        SynthRenderer(room_only, bank).RenderDepth(camera, pose, 96, 72);
    ImageF expected(96, 72, 1, std::numeric_limits<float>::infinity());
    // Per pixel: objects in front of the room.
    std::vector<int> hits(depth.size(), 0);
    for (size_t i = 1; i < scene.primitives.size(); ++i) {
      SynthScene single = scene;
      single.primitives = {scene.primitives[0], scene.primitives[i]};
      const ImageF d =
          SynthRenderer(single, bank).RenderDepth(camera, pose, 96, 72);
      for (size_t k = 0; k < d.size(); ++k) {
        if (d.data()[k] > 0.0f)
          expected.data()[k] = std::min(expected.data()[k], d.data()[k]);
        hits[k] += d.data()[k] < room.data()[k];
      }
    }
    for (size_t k = 0; k < depth.size(); ++k) {
      ASSERT_EQ(depth.data()[k], expected.data()[k])
          << "scene " << seed << " pixel " << k;
      // Pixels where objects overlap on screen (one hides another).
      occluded += hits[k] >= 2;
    }
    ++compared;
  }
  EXPECT_GE(compared, 30);
  EXPECT_GT(occluded, 2000);
}

TEST(SynthRenderer, ObjectCrossingAWallIsCutByTheWall) {
  // An object reaching through a wall: beyond the wall the ray must stop at
  // the wall, not at the object's outer part.
  const TextureBank bank(1, SmallBank());
  SynthScene scene = RoomScene(bank);  // walls at x = +-3, y = +-1.5, z = +-4
  SynthPrimitive box;
  box.shape = SynthShape::kBox;
  // Crosses the wall z = 4 beside the optical axis: the camera sees its inner
  // side face (x = 1), which runs on behind the wall.
  box.center = Eigen::Vector3d(1.5, 0.0, 4.2);
  box.half_size = Eigen::Vector3d(0.5, 0.5, 0.5);
  box.material = 0;
  scene.primitives.push_back(box);
  const SynthRenderer renderer(scene, bank);
  const PinholeCamera camera = Camera64x48();
  const Rigid3d pose = LookAt(Eigen::Vector3d(0.0, 0.0, 0.0),
                              Eigen::Vector3d(0.0, 0.0, 4.0), 0.0);
  Image<uint16_t> ids;
  const Frame frame = renderer.Render(camera, pose, 64, 48,
                                      PhotometricParams::Identity(), &ids);
  int box_pixels = 0, wall_pixels = 0;
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      const double wall =
          AnalyticPlaneDepth(camera, pose, x, y, Eigen::Vector3d::UnitZ(), 4.0);
      if (ids.at(x, y) / 8 == 1) {
        ++box_pixels;
        EXPECT_LT(frame.depth.at(x, y), wall) << x << "," << y;
      } else if (ids.at(x, y) == 5) {  // the room's +z face
        ++wall_pixels;
        EXPECT_NEAR(frame.depth.at(x, y), wall, 1e-5 * wall);
      }
      EXPECT_LE(frame.depth.at(x, y), wall * (1 + 1e-6)) << x << "," << y;
    }
  }
  EXPECT_GT(box_pixels, 100);
  EXPECT_GT(wall_pixels, 1000);
}

TEST(SynthRenderer, SensorNoiseIsGaussianAndIndependentPerChannel) {
  // The per-pixel, per-channel sensor noise: zero mean, the drawn sigma, no
  // correlation between channels or neighbours.
  ImageF flat(256, 192, 3, 0.5f);
  PhotometricParams params;
  params.noise_sigma = 0.012f;
  params.noise_seed = 77;
  const ImageRgb8 image = ApplyPhotometric(flat, params);
  const int n = 256 * 192;
  double mean[3] = {0, 0, 0}, var[3] = {0, 0, 0}, m4[3] = {0, 0, 0}, cov01 = 0,
         cov12 = 0, cov_x = 0;
  const double centre = 0.5 * 255.0;
  for (int k = 0; k < n; ++k) {
    double e[3];
    for (int c = 0; c < 3; ++c) e[c] = image.data()[3 * k + c] - centre;
    for (int c = 0; c < 3; ++c) {
      mean[c] += e[c] / n;
      var[c] += e[c] * e[c] / n;
      m4[c] += e[c] * e[c] * e[c] * e[c] / n;
    }
    cov01 += e[0] * e[1] / n;
    cov12 += e[1] * e[2] / n;
    if (k + 1 < n) cov_x += e[0] * (image.data()[3 * (k + 1)] - centre) / n;
  }
  // 0.5 * 255 = 127.5 rounds up, so the quantised mean sits near +0.5.
  const double sigma = 0.012 * 255.0;
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(mean[c], 0.0, 0.6) << c;
    // Quantisation adds about 1/12 of a level squared.
    EXPECT_NEAR(std::sqrt(var[c]), std::sqrt(sigma * sigma + 1.0 / 12), 0.1)
        << c;
    // Gaussian: kurtosis 3 (the quantile table drawn from stops at 3.5
    // sigma); the sum of four uniforms would give 2.7, uniform noise of the
    // same sigma 1.8.
    EXPECT_NEAR(m4[c] / (var[c] * var[c]), 3.0, 0.2) << c;
  }
  EXPECT_LT(std::abs(cov01) / (sigma * sigma), 0.05);
  EXPECT_LT(std::abs(cov12) / (sigma * sigma), 0.05);
  EXPECT_LT(std::abs(cov_x) / (sigma * sigma), 0.05);
  // Deterministic in the seed, different for another seed.
  EXPECT_EQ(ApplyPhotometric(flat, params), image);
  params.noise_seed = 78;
  EXPECT_NE(ApplyPhotometric(flat, params), image);
}

// ApplyPhotometric over widths 1..40 (every split into groups of eight, four
// and single pixels), with gain, bias, vignetting, response curve and noise,
// hashed. kPhotometricHash was recorded with the SSE2 path; the AVX2 path
// must give the same bytes (run with and without REGNET_DISABLE_AVX2).
uint64_t HashOfPhotometricWidths() {
  SynthRandom rng(3);
  uint64_t hash = kFnv1a64Basis;
  for (int w = 1; w <= 40; ++w) {
    ImageF radiance(w, 3, 3);
    for (float& v : radiance.vector())
      v = static_cast<float>(rng.Uniform(-0.1, 1.1));
    PhotometricOptions options;
    const PhotometricParams params = PhotometricParams::Sample(options, rng);
    const ImageRgb8 image = ApplyPhotometric(radiance, params);
    hash = Fnv1a64(image.data(), image.size(), hash);
  }
  return hash;
}

TEST(SynthRenderer, PhotometricBytesOfEveryWidthAreRecorded) {
  constexpr uint64_t kPhotometricHash = 0xc99187d5f2b24d1dull;
  if (!LibmMatchesTheRecording()) GTEST_SKIP() << kOtherLibm;  // powf
  EXPECT_EQ(HashOfPhotometricWidths(), kPhotometricHash);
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
