#include "loaders/synth/synth_scene.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/util/check.h"
#include "loaders/synth/procedural_texture.h"
#include "tests/loaders/synth/synth_test_util.h"

namespace regnet {
namespace {

using test::SmallBank;

// A scene is the room first, then its objects, each inside the room and with
// its materials present; the same seed draws the same scene.
TEST(SynthScene, SampledScenesAreDeterministicAndInsideTheRoom) {
  const TextureBank bank(2, SmallBank());
  SynthSceneOptions options;
  int objects = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    SynthRandom rng(seed), again(seed);
    const SynthScene scene = SampleSynthScene(options, bank, rng);
    const SynthScene same = SampleSynthScene(options, bank, again);
    ASSERT_EQ(scene.primitives.size(), same.primitives.size());
    ASSERT_GE(scene.primitives.size(), 1u + options.min_objects);
    ASSERT_LE(scene.primitives.size(), 1u + options.max_objects);
    const SynthPrimitive& room = scene.primitives[0];
    EXPECT_EQ(room.shape, SynthShape::kRoom);
    EXPECT_GE(2 * room.half_size.x(), options.room_min_size);
    EXPECT_LE(2 * room.half_size.x(), options.room_max_size);
    EXPECT_GE(2 * room.half_size.y(), options.room_min_height);
    EXPECT_LE(2 * room.half_size.y(), options.room_max_height);
    for (size_t i = 0; i < scene.primitives.size(); ++i) {
      const SynthPrimitive& p = scene.primitives[i];
      EXPECT_EQ(p.center, same.primitives[i].center);
      EXPECT_EQ(p.shape, same.primitives[i].shape);
      const int faces =
          p.shape == SynthShape::kRoom || p.shape == SynthShape::kBox ? 6 : 1;
      EXPECT_LE(p.material + faces, static_cast<int>(scene.materials.size()));
      if (i == 0) continue;
      ++objects;
      EXPECT_TRUE(room.IsClear(p.center, 0.0)) << "seed " << seed;
      EXPECT_TRUE(p.world_from_local.isUnitary(1e-9));
    }
    for (const SynthMaterial& m : scene.materials) {
      EXPECT_GE(m.texture, 0);
      EXPECT_LT(m.texture, bank.size());
    }
    EXPECT_LT(scene.light_direction.y(), 0.0);  // from above (y is down)
  }
  EXPECT_GT(objects, 50);
}

// Spheres are textured in longitude arc length: the circumference spans a
// whole number of texture tiles, so the longitude wraps without a seam.
TEST(SynthScene, SphereTexturesWrapOntoWholeTiles) {
  const TextureBank bank(3, SmallBank());
  int spheres = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    SynthRandom rng(seed);
    const SynthScene scene = SampleSynthScene(SynthSceneOptions(), bank, rng);
    for (const SynthPrimitive& p : scene.primitives) {
      if (p.shape != SynthShape::kSphere) continue;
      const SynthMaterial& m = scene.materials[p.material];
      const double tiles = 2.0 * M_PI * p.radius * m.texels_per_unit /
                           bank.TextureWidth(m.texture);
      EXPECT_NEAR(tiles, std::round(tiles), 1e-4);
      EXPECT_GE(std::round(tiles), 1.0);
      EXPECT_EQ(m.angle, 0.0f);
      ++spheres;
    }
  }
  EXPECT_GT(spheres, 5);
}

TEST(SynthPrimitive, IsClearMeasuresTheDistanceToTheSurface) {
  SynthPrimitive box;
  box.shape = SynthShape::kBox;
  box.center = Eigen::Vector3d(1.0, 0.0, 0.0);
  box.half_size = Eigen::Vector3d(0.5, 0.5, 0.5);
  EXPECT_FALSE(box.IsClear(Eigen::Vector3d(1.0, 0.0, 0.0), 0.0));
  EXPECT_TRUE(box.IsClear(Eigen::Vector3d(2.0, 0.0, 0.0), 0.4));
  EXPECT_FALSE(box.IsClear(Eigen::Vector3d(2.0, 0.0, 0.0), 0.6));
  SynthPrimitive sphere;
  sphere.shape = SynthShape::kSphere;
  sphere.radius = 1.0;
  EXPECT_TRUE(sphere.IsClear(Eigen::Vector3d(0.0, 2.0, 0.0), 0.9));
  EXPECT_FALSE(sphere.IsClear(Eigen::Vector3d(0.0, 2.0, 0.0), 1.1));
  SynthPrimitive plane;
  plane.shape = SynthShape::kPlane;
  plane.half_size = Eigen::Vector3d(1.0, 1.0, 0.0);
  EXPECT_FALSE(plane.IsClear(Eigen::Vector3d(0.5, 0.5, 0.1), 0.2));
  EXPECT_TRUE(plane.IsClear(Eigen::Vector3d(0.5, 0.5, 0.3), 0.2));
  SynthPrimitive room;
  room.shape = SynthShape::kRoom;
  room.half_size = Eigen::Vector3d(2.0, 1.0, 2.0);
  EXPECT_TRUE(room.IsClear(Eigen::Vector3d(0.0, 0.0, 0.0), 0.9));
  EXPECT_FALSE(room.IsClear(Eigen::Vector3d(0.0, 0.5, 0.0), 0.6));
  EXPECT_DOUBLE_EQ(box.BoundingRadius(), std::sqrt(0.75));
  EXPECT_DOUBLE_EQ(plane.BoundingRadius(), std::sqrt(2.0));
}

// The target lies on the optical axis in front of the camera, camera y points
// towards world +y (down) without roll, and roll turns about the optical axis.
TEST(LookAt, LooksAtTheTargetWithYDown) {
  const Eigen::Vector3d center(0.5, -0.2, 1.0), target(2.0, 0.3, 4.0);
  const Rigid3d pose = LookAt(center, target, 0.0);
  EXPECT_TRUE(pose.rotation.isUnitary(1e-12));
  EXPECT_NEAR(pose.rotation.determinant(), 1.0, 1e-12);
  EXPECT_TRUE((pose * center).isZero(1e-12));
  const Eigen::Vector3d t = pose * target;
  EXPECT_NEAR(t.x(), 0.0, 1e-12);
  EXPECT_NEAR(t.y(), 0.0, 1e-12);
  EXPECT_NEAR(t.z(), (target - center).norm(), 1e-12);
  const Eigen::Vector3d y_world = pose.rotation.transpose().col(1);
  EXPECT_NEAR(y_world.x(), 0.0, 0.5);
  EXPECT_GT(y_world.y(), 0.8);
  const Rigid3d rolled = LookAt(center, target, 0.3);
  EXPECT_NEAR(RotationAngleDeg(rolled.rotation * pose.rotation.transpose()),
              0.3 * 180.0 / M_PI, 1e-9);
  EXPECT_TRUE((rolled * target).isApprox(t, 1e-12));
}

TEST(RotationAngleDeg, OfAnAxisAngle) {
  for (double angle : {0.0, 0.1, 1.0, 3.0}) {
    const Eigen::Matrix3d r =
        Eigen::AngleAxisd(angle, Eigen::Vector3d(1, -2, 0.5).normalized())
            .toRotationMatrix();
    EXPECT_NEAR(RotationAngleDeg(r), angle * 180.0 / M_PI, 1e-6) << angle;
  }
}

TEST(SynthMotionPreset, NamedPresets) {
  EXPECT_EQ(SynthMotionPreset::ByName("demon").name, "demon");
  EXPECT_EQ(SynthMotionPreset::ByName("demon").max_rotation_deg, 30.0);
  const SynthMotionPreset small = SynthMotionPreset::ByName("small");
  EXPECT_EQ(small.name, "small");
  EXPECT_EQ(small.max_rotation_deg, 5.0);
  EXPECT_EQ(small.max_translation, 0.08);
  EXPECT_NO_THROW(small.Check());
  EXPECT_THROW(SynthMotionPreset::ByName("huge"), Error);
  SynthMotionPreset bad = small;
  bad.min_translation = 0.1;  // above max_translation
  EXPECT_THROW(bad.Check(), Error);
}

// v0 stands in free space looking at a point at least 0.8 away; v1, when
// drawn, keeps the preset's rotation limit, its translation range and the
// free space, and still sees v0's fixation point ahead.
TEST(SampleCameras, KeepFreeSpaceAndThePresetsLimits) {
  const TextureBank bank(4, SmallBank());
  int first = 0, second = 0;
  for (const SynthMotionPreset& motion :
       {SynthMotionPreset::Demon(), SynthMotionPreset::Small()}) {
    for (uint64_t seed = 0; seed < 20; ++seed) {
      SynthRandom rng(seed);
      const SynthScene scene = SampleSynthScene(SynthSceneOptions(), bank, rng);
      Rigid3d cam0_from_world;
      if (!SampleFirstCamera(scene, motion, rng, &cam0_from_world)) continue;
      ++first;
      const Eigen::Vector3d center0 = cam0_from_world.Inverse().translation;
      EXPECT_TRUE(scene.IsFreeSpace(center0, 0.3));
      const double median_depth = 2.0;
      for (int k = 0; k < 20; ++k) {
        Rigid3d cam1_from_world;
        if (!SampleSecondCamera(scene, cam0_from_world, median_depth, motion,
                                rng, &cam1_from_world))
          continue;
        ++second;
        const Eigen::Vector3d center1 = cam1_from_world.Inverse().translation;
        EXPECT_TRUE(scene.IsFreeSpace(center1, 0.2));
        const double distance = (center1 - center0).norm();
        EXPECT_GE(distance, motion.min_translation * median_depth - 1e-9);
        EXPECT_LE(distance, motion.max_translation * median_depth + 1e-9);
        EXPECT_LE(RotationAngleDeg(cam1_from_world.rotation *
                                   cam0_from_world.rotation.transpose()),
                  motion.max_rotation_deg + 1e-9);
        const Eigen::Vector3d fixation =
            center0 +
            median_depth * cam0_from_world.rotation.row(2).transpose();
        EXPECT_GT((cam1_from_world * fixation).z(), 0.0);
      }
    }
  }
  EXPECT_GT(first, 30);
  EXPECT_GT(second, 100);
}

}  // namespace
}  // namespace regnet
