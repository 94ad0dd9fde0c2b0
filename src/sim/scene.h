#pragma once
/// @file Procedural semantic indoor scenes (docs/method.md §8): a triangle mesh with per-triangle
/// class and material for rendering, plus the solids it was built from for ground truth.

#include "core/triangle_mesh.h"

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace semfuse::sim {

/// Surface appearance. Textures are procedural functions of the world position (no image
/// storage), so that any camera sees the same, deterministic pattern.
struct Material {
  float albedo = 0.6f;            ///< mean reflectance in [0, 1]; < ~0.1 is "dark"
  float texture_contrast = 0.3f;  ///< 0 = textureless; relative amplitude of the pattern
  float texture_scale_m = 0.05f;  ///< characteristic size of the pattern
  bool specular = false;          ///< glossy/mirror-like: structured light fails on it
  uint32_t seed = 0;              ///< pattern seed
  /// Kind of procedural pattern: isotropic multi-octave value noise (plaster, fabric, carpet,
  /// stone), wood grain with plank seams, or square floor tiles with grout (in x, y).
  enum class Pattern { kNoise, kWood, kTiles };
  Pattern pattern = Pattern::kNoise;

  /// Reflectance at a world point: albedo modulated by the procedural texture, in [0, 1].
  float reflectance(const Eigen::Vector3f& p_world) const;
};

/// An oriented box or upright cylinder. Solids are the ground truth's source: a point is
/// occupied by the first solid containing it.
struct Solid {
  enum class Shape { kBox, kCylinder };
  Shape shape = Shape::kBox;
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  Eigen::Vector3f half_extent = Eigen::Vector3f::Zero();  ///< box: half sizes; cylinder: (r, r, h/2)
  float yaw_rad = 0;  ///< rotation about world z
  int label = 0;      ///< class index
  int material = 0;   ///< index into Scene::materials
  bool structure = false;  ///< floor, ceiling, wall: labelled only near the room's air (GT)

  bool contains(const Eigen::Vector3f& p) const;
};

/// One named object of a user's mesh (sim/mesh_scene.h): its triangles carry its class.
struct MeshObject {
  std::string name;
  int label = 0;
  /// Every edge shared by an even number of its triangles (after welding equal positions): it
  /// encloses a volume, which the ground truth fills. Open surfaces label only the voxel layer
  /// behind them (against their normal).
  bool closed = false;
  bool structure = false;  ///< class ceiling, floor or wall: labelled only near the air (GT)
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  ///< area-weighted, of its triangles
  size_t triangles = 0;
};

struct Scene {
  std::vector<std::string> classes;  ///< free space excluded (SSCNet-11 by default)
  std::vector<Material> materials;
  std::vector<Solid> solids;
  /// The render mesh: triangles of all solids' visible faces, in world metres, z up.
  core::TriangleMesh mesh;
  std::vector<uint8_t> triangle_label;      ///< per triangle
  std::vector<uint16_t> triangle_material;  ///< per triangle
  /// The room's air: the footprint (a union of axis-aligned rectangles, [x0, y0, x1, y1]) from
  /// z = floor_z_m to floor_z_m + height_m. Everything outside it is unobservable.
  std::vector<Eigen::Vector4f> footprint;
  float height_m = 2.6f;
  float floor_z_m = 0;
  uint64_t seed = 0;
  /// Scenes made from a user's mesh have no solids; their objects and each triangle's object
  /// take the solids' place (ground truth, free-space tests, look-at targets).
  std::vector<MeshObject> objects;
  std::vector<uint32_t> triangle_object;

  bool inAir(const Eigen::Vector3f& p) const;  ///< inside the room's footprint and height
  Eigen::Vector3f boundsMin() const;           ///< of the mesh
  Eigen::Vector3f boundsMax() const;
};

struct SceneOptions {
  double min_height_m = 2.4, max_height_m = 3.0;
  double min_side_m = 3.0, max_side_m = 6.0;
  double l_shape_probability = 0.4;
  int min_furniture = 6, max_furniture = 14;
};

/// A random furnished room: rectangular or L-shaped footprint, floor, ceiling, walls with
/// window and door openings, furniture of the SSCNet-11 classes assembled from boxes and
/// cylinders (beds with headboards, tables with legs, chairs with backs, sofas, cabinets and
/// shelves, TVs on stands, small objects on tables and shelves), placed by rejection sampling
/// without overlap, standing on the floor or on a support, aligned to walls with some jitter.
/// Deterministic for a seed.
Scene generateRoom(uint64_t seed, const SceneOptions& options = {});

/// A floor of rows × cols generated rooms side by side, for scenes larger than one room: room
/// (r, c) is generateRoom of a seed derived from `seed` and its index, all of the same height
/// (the middle of the options' range), placed on a regular pitch of max_side_m + 0.5 m, so
/// walls never overlap. The floor's footprint is the union of the rooms'. `rooms`, when given,
/// receives each placed room on its own (for per-room trajectories). Deterministic for a seed.
Scene generateFloor(uint64_t seed, int rows, int cols, const SceneOptions& options = {},
                    std::vector<Scene>* rooms = nullptr);

/// Appends the triangles of `solid` (all faces; caps for cylinders) to the scene's mesh.
void addSolidToMesh(Scene& scene, const Solid& solid, int cylinder_segments = 24);

}  // namespace semfuse::sim
