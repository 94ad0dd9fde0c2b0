#pragma once
/// @file Material palette of generated rooms: surface kinds with realistic ranges of albedo,
/// texture contrast and scale, so that stereo fails on textureless paint and structured light
/// on dark or specular surfaces (docs/method.md §8).

#include "sim/internal/scene_random.h"
#include "sim/scene.h"

namespace semfuse::sim::internal {

enum class MaterialKind {
  kPaint,      ///< walls: mostly textureless (contrast 0), sometimes faint plaster
  kCeiling,    ///< white, almost always textureless
  kFloorWood,  ///< planks, strong grain
  kFloorTile,  ///< tiles with grout
  kCarpet,     ///< fine noise, sometimes dark
  kWood,       ///< furniture wood, strong grain, light to very dark
  kLacquer,    ///< painted furniture: nearly textureless, sometimes glossy
  kFabric,     ///< upholstery and bedding: fine noise of varied contrast
  kLeather,    ///< dark, glossy
  kMetal,      ///< legs and frames: specular, low texture
  kGlass,      ///< window panes: specular, textureless
  kScreen,     ///< TV screens: black and glossy
  kPlastic,    ///< small objects: any colour, low texture
  kCeramic,    ///< cups and vases: glossy
  kPaper,      ///< books and boxes: strong fine texture
  kPlant,      ///< foliage: dark, strong texture
};

/// Appends a random material of the kind to scene->materials and returns its index.
int addMaterial(Scene* scene, MaterialKind kind, SceneRng& rng);

}  // namespace semfuse::sim::internal
