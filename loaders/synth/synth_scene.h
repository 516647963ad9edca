#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/geometry/rigid3.h"
#include "loaders/synth/procedural_texture.h"

namespace regnet {

// How a surface looks: a texture of the bank mapped with a scale, rotation and
// offset, then a colour transform (so one texture yields many appearances).
struct SynthMaterial {
  // Index into the TextureBank.
  int texture = 0;
  // Texture scale: texels per scene unit along the surface.
  float texels_per_unit = 128.0f;
  // Rotation of the texture axes on the surface (radians).
  float angle = 0.0f;
  // Offset of the texture origin, in texels.
  Eigen::Vector2f offset = Eigen::Vector2f::Zero();
  // colour = color_matrix * texel + color_offset (linear, [0, 1] scale).
  Eigen::Matrix3f color_matrix = Eigen::Matrix3f::Identity();
  Eigen::Vector3f color_offset = Eigen::Vector3f::Zero();
};

enum class SynthShape {
  // An axis box seen from inside: the room's walls, floor and ceiling.
  kRoom,
  // An oriented box seen from outside.
  kBox,
  // A two-sided rectangle in its local x-y plane.
  kPlane,
  // A sphere, textured in its own longitude / latitude arc lengths.
  kSphere,
};

// One analytic primitive. Faces of rooms and boxes are numbered 0..5 for the
// local axes -x, +x, -y, +y, -z, +z and use materials material .. material + 5.
struct SynthPrimitive {
  SynthShape shape = SynthShape::kBox;
  // Centre in the world frame.
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  // Columns: the primitive's local axes in the world frame (a rotation).
  Eigen::Matrix3d world_from_local = Eigen::Matrix3d::Identity();
  // Room / box: half extents along the local axes; plane: half sizes in x, y (z
  // unused).
  Eigen::Vector3d half_size = Eigen::Vector3d::Ones();
  // Sphere radius.
  double radius = 1.0;
  // First material index (rooms and boxes use six, one per face).
  int material = 0;

  // Radius of a sphere about `center` that contains the primitive.
  double BoundingRadius() const;
  // True when `point` is farther than `margin` outside the primitive (for a
  // room: inside it, farther than `margin` from every wall).
  bool IsClear(const Eigen::Vector3d& point, double margin) const;
};

// A static scene: primitives[0] is the room; the rest are objects inside it.
// World frame: y points down (the floor is the room's +y face), as camera y
// does.
struct SynthScene {
  std::vector<SynthPrimitive> primitives;
  std::vector<SynthMaterial> materials;
  // Unit vector towards a directional light (world frame).
  Eigen::Vector3d light_direction =
      Eigen::Vector3d(0.3, -1.0, 0.2).normalized();
  // Lambertian shading = ambient + diffuse * max(0, n . light);
  // view-independent, so brightness constancy holds before photometric changes.
  double ambient = 0.5;
  double diffuse = 0.5;

  // True when `point` is inside the room and clear of every object by `margin`.
  bool IsFreeSpace(const Eigen::Vector3d& point, double margin) const;
};

struct SynthSceneOptions {
  // Room side lengths (x and z) are drawn uniformly in [min, max] scene units.
  double room_min_size = 4.0;
  double room_max_size = 10.0;
  // Room height (y) range.
  double room_min_height = 2.5;
  double room_max_height = 4.5;
  // Number of objects (boxes, planes, spheres) in the room.
  int min_objects = 3;
  int max_objects = 10;
  // Object size (box half extent, sphere radius, plane half size) range.
  double min_object_size = 0.15;
  double max_object_size = 1.0;
  // Probability that a surface uses an image texture when the bank holds any.
  double image_texture_probability = 0.5;
  // Texture scale range: how many scene units one texture tile spans.
  double min_tile_size = 0.4;
  double max_tile_size = 4.0;

  void Check() const;
};

// Draws a room with textured walls and random objects inside it.
SynthScene SampleSynthScene(const SynthSceneOptions& options,
                            const TextureBank& bank, SynthRandom& rng);

// Camera motion between the two views of a pair.
struct SynthMotionPreset {
  // Name as given to --motion.
  std::string name = "demon";
  // Pairs whose relative rotation exceeds this are redrawn (degrees).
  double max_rotation_deg = 30.0;
  // |t01| as a fraction of v0's median depth, drawn uniformly in [min, max].
  double min_translation = 0.02;
  double max_translation = 0.5;
  // v1 looks at v0's fixation point (median depth on v0's optical axis), then
  // turns by a random rotation of up to this angle (degrees) about a random
  // axis.
  double max_perturbation_deg = 12.0;
  // Roll of v0 about its optical axis (degrees, uniform in +-); v1 inherits it.
  double max_roll_deg = 10.0;

  void Check() const;

  // DeMoN-like baselines: rotations up to about 30 deg, translations up to 0.5
  // x the median depth.
  static SynthMotionPreset Demon();
  // Small motion (video-like, e.g. consecutive TUM frames): up to about 5 deg
  // and 0.08 x the median depth.
  static SynthMotionPreset Small();
  // "demon" or "small"; throws regnet::Error naming the valid presets
  // otherwise.
  static SynthMotionPreset ByName(const std::string& name);
};

// A camera pose looking from `center` at `target` with `roll_rad` about the
// optical axis; camera y points as close to world +y (down) as the view
// direction allows.
Rigid3d LookAt(const Eigen::Vector3d& center, const Eigen::Vector3d& target,
               double roll_rad);

// v0: a pose in the room's free space that looks at an object (mostly) or a
// random point of the room, rolled by up to the preset's max_roll_deg. Returns
// false when no such pose was found in a bounded number of draws (a crowded
// scene).
bool SampleFirstCamera(const SynthScene& scene, const SynthMotionPreset& motion,
                       SynthRandom& rng, Rigid3d* cam0_from_world);

// v1 for v0 = cam0_from_world with median depth `median_depth`: translated by
// the preset's fraction of the median depth in a random direction, turned by
// the smallest rotation that keeps v0's fixation point (median depth on the
// optical axis) centred, then perturbed. Returns false (and leaves
// *cam1_from_world unspecified) when the pose leaves the free space or exceeds
// the preset's rotation limit; the caller redraws.
bool SampleSecondCamera(const SynthScene& scene, const Rigid3d& cam0_from_world,
                        double median_depth, const SynthMotionPreset& motion,
                        SynthRandom& rng, Rigid3d* cam1_from_world);

// Rotation angle of a rotation matrix in degrees.
double RotationAngleDeg(const Eigen::Matrix3d& rotation);

}  // namespace regnet
