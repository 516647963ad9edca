#include "loaders/synth/synth_renderer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/util/fnv1a.h"
#include "loaders/synth/procedural_texture.h"
#include "loaders/synth/synth_scene.h"
#include "tests/loaders/synth/synth_recorded_pixels.h"
#include "tests/loaders/synth/synth_test_util.h"

namespace regnet {
namespace {

using test::SmallBank;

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

}  // namespace
}  // namespace regnet
