#include "loaders/synth/synth_scene.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/util/check.h"

namespace regnet {

namespace {

constexpr double kDegToRad = M_PI / 180.0;

Eigen::Matrix3d RandomRotation(SynthRandom& rng) {
  Eigen::Quaterniond q(rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal());
  if (q.norm() < 1e-9) return Eigen::Matrix3d::Identity();
  return q.normalized().toRotationMatrix();
}

double LogUniform(SynthRandom& rng, double lo, double hi) {
  return std::exp(rng.Uniform(std::log(lo), std::log(hi)));
}

SynthMaterial RandomMaterial(const SynthSceneOptions& options,
                             const TextureBank& bank, SynthRandom& rng) {
  SynthMaterial m;
  const bool image = bank.num_images() > 0 &&
                     (bank.num_procedural() == 0 ||
                      rng.Bernoulli(options.image_texture_probability));
  m.texture =
      image ? bank.num_procedural() + rng.UniformInt(0, bank.num_images() - 1)
            : rng.UniformInt(0, bank.num_procedural() - 1);
  const int width = bank.TextureWidth(m.texture);
  const double tile =
      LogUniform(rng, options.min_tile_size, options.max_tile_size);
  m.texels_per_unit = static_cast<float>(width / tile);
  m.angle = static_cast<float>(rng.Uniform(0.0, 2.0 * M_PI));
  m.offset = Eigen::Vector2f(static_cast<float>(rng.Uniform(0.0, width)),
                             static_cast<float>(rng.Uniform(0.0, width)));
  // Colour transform: overall gain, per-channel gain, and for procedural
  // textures sometimes a channel permutation or a pull towards grey, so that
  // one texture of the bank shows in many colours.
  const float gain = static_cast<float>(rng.Uniform(0.6, 1.25));
  Eigen::Vector3f channel_gain;
  for (int c = 0; c < 3; ++c) {
    channel_gain[c] = gain * static_cast<float>(rng.Uniform(image ? 0.9 : 0.7,
                                                            image ? 1.1 : 1.3));
  }
  Eigen::Matrix3f mix = Eigen::Matrix3f::Identity();
  if (!image) {
    const double kind = rng.Uniform();
    const float a = static_cast<float>(rng.Uniform(0.3, 1.0));
    if (kind < 0.3) {
      int perm[3] = {0, 1, 2};
      for (int i = 2; i > 0; --i)
        std::swap(perm[i], perm[rng.UniformInt(0, i)]);
      Eigen::Matrix3f p = Eigen::Matrix3f::Zero();
      for (int i = 0; i < 3; ++i) p(i, perm[i]) = 1.0f;
      mix = (1 - a) * Eigen::Matrix3f::Identity() + a * p;
    } else if (kind < 0.5) {
      mix = (1 - a) * Eigen::Matrix3f::Identity() +
            a * Eigen::Matrix3f::Constant(1.0f / 3.0f);
    }
  }
  m.color_matrix = channel_gain.asDiagonal() * mix;
  for (int c = 0; c < 3; ++c) {
    m.color_offset[c] = static_cast<float>(rng.Uniform(-0.05, 0.08));
  }
  return m;
}

}  // namespace

double SynthPrimitive::BoundingRadius() const {
  switch (shape) {
    case SynthShape::kRoom:
    case SynthShape::kBox:
      return half_size.norm();
    case SynthShape::kPlane:
      return half_size.head<2>().norm();
    case SynthShape::kSphere:
    default:
      return radius;
  }
}

bool SynthPrimitive::IsClear(const Eigen::Vector3d& point,
                             double margin) const {
  const Eigen::Vector3d p = world_from_local.transpose() * (point - center);
  switch (shape) {
    case SynthShape::kRoom:
      return (p.cwiseAbs().array() < half_size.array() - margin).all();
    case SynthShape::kBox:
      return (p.cwiseAbs() - half_size).cwiseMax(0.0).norm() > margin;
    case SynthShape::kPlane: {
      const Eigen::Vector3d d(std::max(std::abs(p.x()) - half_size.x(), 0.0),
                              std::max(std::abs(p.y()) - half_size.y(), 0.0),
                              std::abs(p.z()));
      return d.norm() > margin;
    }
    case SynthShape::kSphere:
    default:
      return p.norm() - radius > margin;
  }
}

bool SynthScene::IsFreeSpace(const Eigen::Vector3d& point,
                             double margin) const {
  for (const auto& primitive : primitives) {
    if (!primitive.IsClear(point, margin)) return false;
  }
  return true;
}

void SynthSceneOptions::Check() const {
  REGNET_CHECK(room_min_size > 0 && room_max_size >= room_min_size)
      << "room size range must satisfy 0 < min <= max, got [" << room_min_size
      << ", " << room_max_size << "]";
  REGNET_CHECK(room_min_height > 0 && room_max_height >= room_min_height)
      << "room height range must satisfy 0 < min <= max, got ["
      << room_min_height << ", " << room_max_height << "]";
  REGNET_CHECK(min_objects >= 0 && max_objects >= min_objects)
      << "object count range must satisfy 0 <= min <= max, got [" << min_objects
      << ", " << max_objects << "]";
  REGNET_CHECK(min_object_size > 0 && max_object_size >= min_object_size)
      << "object size range must satisfy 0 < min <= max";
  REGNET_CHECK(image_texture_probability >= 0 && image_texture_probability <= 1)
      << "image texture probability must be in [0, 1]";
  REGNET_CHECK(min_tile_size > 0 && max_tile_size >= min_tile_size)
      << "tile size range must satisfy 0 < min <= max";
}

SynthScene SampleSynthScene(const SynthSceneOptions& options,
                            const TextureBank& bank, SynthRandom& rng) {
  options.Check();
  SynthScene scene;
  auto add_materials = [&](int count) {
    const int first = static_cast<int>(scene.materials.size());
    for (int i = 0; i < count; ++i)
      scene.materials.push_back(RandomMaterial(options, bank, rng));
    return first;
  };

  SynthPrimitive room;
  room.shape = SynthShape::kRoom;
  room.half_size =
      0.5 * Eigen::Vector3d(
                rng.Uniform(options.room_min_size, options.room_max_size),
                rng.Uniform(options.room_min_height, options.room_max_height),
                rng.Uniform(options.room_min_size, options.room_max_size));
  room.material = add_materials(6);
  scene.primitives.push_back(room);

  const int num_objects =
      rng.UniformInt(options.min_objects, options.max_objects);
  for (int i = 0; i < num_objects; ++i) {
    SynthPrimitive object;
    const double kind = rng.Uniform();
    const double size =
        LogUniform(rng, options.min_object_size, options.max_object_size);
    object.world_from_local = RandomRotation(rng);
    if (kind < 0.4) {
      object.shape = SynthShape::kBox;
      for (int k = 0; k < 3; ++k)
        object.half_size[k] = size * rng.Uniform(0.35, 1.0);
      object.material = add_materials(6);
    } else if (kind < 0.7) {
      object.shape = SynthShape::kPlane;
      object.half_size = Eigen::Vector3d(size * rng.Uniform(0.5, 1.5),
                                         size * rng.Uniform(0.5, 1.5), 0.0);
      object.material = add_materials(1);
    } else {
      object.shape = SynthShape::kSphere;
      object.radius = size;
      object.material = add_materials(1);
      // Longitude must wrap onto whole texture tiles (no seam), so the texture
      // is not rotated and the circumference spans an integer number of tiles.
      SynthMaterial& m = scene.materials.back();
      const int width = bank.TextureWidth(m.texture);
      const double circumference = 2.0 * M_PI * size;
      const double tiles =
          std::max(1.0, std::round(circumference * m.texels_per_unit / width));
      m.texels_per_unit = static_cast<float>(tiles * width / circumference);
      m.angle = 0.0f;
    }
    const double extent = object.BoundingRadius();
    for (int k = 0; k < 3; ++k) {
      const double free =
          std::max(room.half_size[k] - extent - 0.05, 0.1 * room.half_size[k]);
      object.center[k] = rng.Uniform(-free, free);
    }
    scene.primitives.push_back(object);
  }

  // Light from above (y is down) with a random tilt; shading level per scene.
  Eigen::Vector3d light = rng.UnitVector();
  light.y() = -std::abs(light.y()) - 0.5;
  scene.light_direction = light.normalized();
  scene.ambient = rng.Uniform(0.35, 0.65);
  scene.diffuse = 1.0 - scene.ambient + rng.Uniform(-0.1, 0.15);
  return scene;
}

void SynthMotionPreset::Check() const {
  REGNET_CHECK(max_rotation_deg > 0 && max_rotation_deg < 180)
      << "motion preset '" << name << "': max rotation must be in (0, 180) deg";
  REGNET_CHECK(min_translation >= 0 && max_translation >= min_translation)
      << "motion preset '" << name
      << "': translation range must satisfy 0 <= min <= max";
  REGNET_CHECK(max_perturbation_deg >= 0 && max_roll_deg >= 0)
      << "motion preset '" << name << "': angles must be >= 0";
}

SynthMotionPreset SynthMotionPreset::Demon() { return SynthMotionPreset(); }

SynthMotionPreset SynthMotionPreset::Small() {
  SynthMotionPreset p;
  p.name = "small";
  p.max_rotation_deg = 5.0;
  p.min_translation = 0.005;
  p.max_translation = 0.08;
  p.max_perturbation_deg = 2.0;
  p.max_roll_deg = 10.0;
  return p;
}

SynthMotionPreset SynthMotionPreset::ByName(const std::string& name) {
  if (name == "demon") return Demon();
  if (name == "small") return Small();
  REGNET_THROW() << "unknown motion preset '" << name
                 << "' (expected demon or small)";
}

double RotationAngleDeg(const Eigen::Matrix3d& rotation) {
  const double c = std::clamp((rotation.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) / kDegToRad;
}

Rigid3d LookAt(const Eigen::Vector3d& center, const Eigen::Vector3d& target,
               double roll_rad) {
  const Eigen::Vector3d z = (target - center).normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z);
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d world_from_cam;
  world_from_cam << x, y, z;
  world_from_cam =
      world_from_cam *
      Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d cam_from_world = world_from_cam.transpose();
  return Rigid3d(cam_from_world, -cam_from_world * center);
}

bool SampleFirstCamera(const SynthScene& scene, const SynthMotionPreset& motion,
                       SynthRandom& rng, Rigid3d* cam0_from_world) {
  REGNET_CHECK(!scene.primitives.empty() &&
               scene.primitives[0].shape == SynthShape::kRoom)
      << "synthetic scene must start with its room";
  const SynthPrimitive& room = scene.primitives[0];
  const int num_objects = static_cast<int>(scene.primitives.size()) - 1;
  for (int attempt = 0; attempt < 200; ++attempt) {
    Eigen::Vector3d local;
    for (int k = 0; k < 3; ++k) {
      const double free = std::max(0.8 * room.half_size[k] - 0.2, 0.05);
      local[k] = rng.Uniform(-free, free);
    }
    const Eigen::Vector3d center = room.center + room.world_from_local * local;
    if (!scene.IsFreeSpace(center, 0.3)) continue;
    Eigen::Vector3d target;
    if (num_objects > 0 && rng.Bernoulli(0.75)) {
      const SynthPrimitive& object =
          scene.primitives[rng.UniformInt(1, num_objects)];
      target = object.center + 0.3 * object.BoundingRadius() * rng.UnitVector();
    } else {
      for (int k = 0; k < 3; ++k) {
        local[k] =
            rng.Uniform(-0.9 * room.half_size[k], 0.9 * room.half_size[k]);
      }
      target = room.center + room.world_from_local * local;
    }
    if ((target - center).norm() < 0.8) continue;
    const double roll =
        rng.Uniform(-motion.max_roll_deg, motion.max_roll_deg) * kDegToRad;
    *cam0_from_world = LookAt(center, target, roll);
    return true;
  }
  return false;
}

bool SampleSecondCamera(const SynthScene& scene, const Rigid3d& cam0_from_world,
                        double median_depth, const SynthMotionPreset& motion,
                        SynthRandom& rng, Rigid3d* cam1_from_world) {
  const Eigen::Matrix3d world_from_cam0 = cam0_from_world.rotation.transpose();
  const Eigen::Vector3d center0 =
      -world_from_cam0 * cam0_from_world.translation;
  const Eigen::Vector3d axis0 = world_from_cam0.col(2);
  const Eigen::Vector3d fixation = center0 + median_depth * axis0;

  const double distance =
      rng.Uniform(motion.min_translation, motion.max_translation) *
      median_depth;
  const Eigen::Vector3d center1 = center0 + distance * rng.UnitVector();
  const Eigen::Vector3d perturbation_axis = rng.UnitVector();
  const double perturbation =
      rng.Uniform(0.0, motion.max_perturbation_deg) * kDegToRad;
  if (!scene.IsFreeSpace(center1, 0.2)) return false;
  const Eigen::Vector3d to_fixation = fixation - center1;
  if (to_fixation.norm() < 0.3) return false;

  // Smallest world rotation that turns v0's optical axis towards the fixation
  // point from the new centre; v1 keeps v0's roll up to that turn.
  const Eigen::Matrix3d turn =
      Eigen::Quaterniond::FromTwoVectors(axis0, to_fixation.normalized())
          .toRotationMatrix();
  // The perturbation acts in the camera frame: cam1_from_world = P * (turn *
  // w_c0)^T.
  const Eigen::Matrix3d perturb =
      Eigen::AngleAxisd(perturbation, perturbation_axis).toRotationMatrix();
  const Eigen::Matrix3d rotation1 =
      perturb * (turn * world_from_cam0).transpose();
  const Eigen::Matrix3d relative =
      rotation1 * cam0_from_world.rotation.transpose();
  if (RotationAngleDeg(relative) > motion.max_rotation_deg) return false;
  *cam1_from_world = Rigid3d(rotation1, -rotation1 * center1);
  return true;
}

}  // namespace regnet
