#pragma once
/// @file Scenes from a user's labelled mesh (`semfuse simulate --mesh`, docs/simulator.md):
/// objects classed by a map of name patterns, procedural materials, the mesh's bounding box as
/// the observable air, and the inside test that stands in for the solids of generated rooms.

#include "core/class_map.h"
#include "core/labelled_mesh.h"
#include "sim/renderer.h"
#include "sim/scene.h"

#include <Eigen/Core>
#include <cstdint>

namespace semfuse::sim {

/// A scene of `mesh` (z up, metres): one MeshObject per named object with its class from
/// `map` (objects without triangles dropped), a noise-textured material per object (albedo
/// and pattern scale drawn from `seed`, so that stereo finds texture), closedness by edge
/// parity, ceiling/floor/wall objects marked structure, and the air = the mesh's bounding box.
/// Throws std::invalid_argument for an empty mesh, bad indices or non-finite vertices, more
/// than 65535 objects, or a map that does not class every object.
Scene sceneFromMesh(const core::LabelledMesh& mesh, const core::ClassMap& map, uint64_t seed);

/// The first closed object of a mesh scene containing `p` (scene order), or −1: the parity of
/// hits along rays in +x, +y and +z from p, by majority of the three (a ray through an edge or
/// vertex may count a crossing twice; two rays out of three rarely do).
int enclosingObject(const Scene& scene, const Renderer& renderer, const Eigen::Vector3f& p);

}  // namespace semfuse::sim
