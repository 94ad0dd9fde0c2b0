#include "sim/mesh_scene.h"

#include "core/random.h"
#include "sim/internal/mesh_parity.h"

#include <algorithm>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace semfuse::sim {

namespace {

/// Equal positions get equal ids: files often repeat a vertex per face (triangle soups), and
/// closedness is a property of the surface, not of the indexing.
std::vector<uint32_t> weldedVertexIds(const std::vector<Eigen::Vector3f>& vertices) {
  struct Key {
    uint32_t bits[3];
    bool operator==(const Key& o) const { return std::memcmp(bits, o.bits, sizeof bits) == 0; }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      return size_t(core::mixSeed(k.bits[0] ^ (uint64_t(k.bits[1]) << 21) ^ (uint64_t(k.bits[2]) << 42)));
    }
  };
  std::unordered_map<Key, uint32_t, KeyHash> ids;
  std::vector<uint32_t> out(vertices.size());
  for (size_t i = 0; i < vertices.size(); ++i) {
    Key k;
    for (int a = 0; a < 3; ++a) {
      const float v = vertices[i][a] == 0.f ? 0.f : vertices[i][a];  // −0 and +0 are one position
      std::memcpy(&k.bits[a], &v, sizeof v);
    }
    out[i] = ids.emplace(k, uint32_t(ids.size())).first->second;
  }
  return out;
}

}  // namespace

Scene sceneFromMesh(const core::LabelledMesh& in, const core::ClassMap& map, uint64_t seed) {
  const core::TriangleMesh& mesh = in.mesh;
  if (mesh.triangles.empty()) throw std::invalid_argument("the mesh has no triangles");
  if (in.triangle_object.size() != mesh.triangles.size())
    throw std::invalid_argument("the mesh has " + std::to_string(mesh.triangles.size()) +
                                " triangles but " + std::to_string(in.triangle_object.size()) +
                                " object indices");
  for (size_t i = 0; i < mesh.vertices.size(); ++i)
    if (!mesh.vertices[i].allFinite())
      throw std::invalid_argument("vertex " + std::to_string(i) + " is not finite");
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    if (tri.minCoeff() < 0 || tri.maxCoeff() >= int(mesh.vertices.size()))
      throw std::invalid_argument("triangle " + std::to_string(t) + " indexes a vertex out of range");
    if (in.triangle_object[t] >= in.object_names.size())
      throw std::invalid_argument("triangle " + std::to_string(t) + " has no object");
  }
  const std::vector<int> classes = map.classify(in.object_names);

  // Objects in file order, those without triangles dropped.
  std::vector<int> object_of(in.object_names.size(), -1);
  std::vector<size_t> count(in.object_names.size(), 0);
  for (uint32_t o : in.triangle_object) ++count[o];
  Scene scene;
  scene.classes = map.classes;
  scene.seed = seed;
  for (size_t o = 0; o < in.object_names.size(); ++o) {
    if (count[o] == 0) continue;
    object_of[o] = int(scene.objects.size());
    MeshObject obj;
    obj.name = in.object_names[o];
    obj.label = classes[o];
    const std::string& cls = map.classes[size_t(classes[o])];
    obj.structure = cls == "ceiling" || cls == "floor" || cls == "wall";
    obj.triangles = count[o];
    scene.objects.push_back(obj);
  }
  if (scene.objects.size() > 65535) throw std::invalid_argument("more than 65535 objects");

  scene.mesh.vertices = mesh.vertices;
  scene.mesh.triangles = mesh.triangles;
  std::vector<double> area(scene.objects.size(), 0);
  std::vector<Eigen::Vector3d> weighted(scene.objects.size(), Eigen::Vector3d::Zero());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const uint32_t o = uint32_t(object_of[in.triangle_object[t]]);
    scene.triangle_object.push_back(o);
    scene.triangle_label.push_back(uint8_t(scene.objects[o].label));
    scene.triangle_material.push_back(uint16_t(o));
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3d a = mesh.vertices[tri[0]].cast<double>(), b = mesh.vertices[tri[1]].cast<double>(),
                          c = mesh.vertices[tri[2]].cast<double>();
    const double w = 0.5 * (b - a).cross(c - a).norm();
    area[o] += w;
    weighted[o] += w * (a + b + c) / 3;
  }
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    if (area[o] > 0) scene.objects[o].centroid = (weighted[o] / area[o]).cast<float>();
  }

  // Closed: every undirected edge of the object's (welded) triangles used an even number of
  // times, so that a ray from outside crosses its surface an even number of times.
  const std::vector<uint32_t> weld = weldedVertexIds(mesh.vertices);
  std::vector<std::unordered_map<uint64_t, uint32_t>> edges(scene.objects.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = weld[size_t(mesh.triangles[t][e])], b = weld[size_t(mesh.triangles[t][(e + 1) % 3])];
      if (a == b) continue;  // degenerate triangle
      ++edges[scene.triangle_object[t]][(uint64_t(std::min(a, b)) << 32) | std::max(a, b)];
    }
  }
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    bool closed = !edges[o].empty();
    for (const auto& [edge, uses] : edges[o]) closed = closed && uses % 2 == 0;
    scene.objects[o].closed = closed;
  }

  // Materials: textured noise of varied tone and scale per object, so that stereo matches.
  std::mt19937_64 rng(core::mixSeed(seed ^ 0x6D6573685F6D6174ull));
  std::uniform_real_distribution<float> albedo(0.3f, 0.8f), scale(0.03f, 0.1f), contrast(0.25f, 0.45f);
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    Material m;
    m.albedo = albedo(rng);
    m.texture_scale_m = scale(rng);
    m.texture_contrast = contrast(rng);
    m.seed = uint32_t(rng());
    m.pattern = Material::Pattern::kNoise;
    scene.materials.push_back(m);
  }

  const Eigen::Vector3f lo = scene.boundsMin(), hi = scene.boundsMax();
  scene.footprint = {Eigen::Vector4f(lo.x(), lo.y(), hi.x(), hi.y())};
  scene.floor_z_m = lo.z();
  scene.height_m = hi.z() - lo.z();
  return scene;
}

namespace internal {

std::vector<InsideSpan> insideSpans(const Scene& scene,
                                    const std::vector<std::pair<float, uint32_t>>& hits) {
  std::vector<InsideSpan> spans;
  std::unordered_map<uint32_t, float> open;  // object -> where the ray entered it
  for (const auto& [t, triangle] : hits) {
    const uint32_t o = scene.triangle_object[triangle];
    if (!scene.objects[o].closed) continue;
    const auto it = open.find(o);
    if (it == open.end()) {
      open.emplace(o, t);
    } else {
      spans.push_back({it->second, t, o});
      open.erase(it);
    }
  }
  return spans;
}

int objectAt(const std::vector<InsideSpan>& spans, float t) {
  int best = -1;
  for (const InsideSpan& s : spans)
    if (s.enter <= t && t < s.exit && (best < 0 || int(s.object) < best)) best = int(s.object);
  return best;
}

}  // namespace internal

int enclosingObject(const Scene& scene, const Renderer& renderer, const Eigen::Vector3f& p) {
  const Eigen::Vector3f lo = scene.boundsMin(), hi = scene.boundsMax();
  int found[3];
  for (int a = 0; a < 3; ++a) {
    // From outside the bounding box, so that the parity counts from "outside every object".
    Eigen::Vector3f origin = p;
    origin[a] = lo[a] - 0.01f;
    const float t = p[a] - origin[a];
    const float t_max = hi[a] + 0.01f - origin[a];
    if (t <= 0 || p[a] >= hi[a]) return -1;
    found[a] = internal::objectAt(
        internal::insideSpans(scene, renderer.castRayAll(origin, Eigen::Vector3f::Unit(a), t_max)), t);
  }
  return internal::voteOfThree(found[0], found[1], found[2]);
}

}  // namespace semfuse::sim
