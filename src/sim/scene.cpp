#include "sim/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "sim/internal/room_generator.h"

namespace semfuse::sim {

namespace {

/// 32-bit integer hash (lowbias32 by C. Wellons): decorrelates neighbouring lattice cells.
inline uint32_t hash32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

inline uint32_t hashCell(int x, int y, int z, uint32_t seed) {
  return hash32(uint32_t(x) * 0x8da6b343U ^
                hash32(uint32_t(y) * 0xd8163841U ^ hash32(uint32_t(z) * 0xcb1ab31fU ^ seed)));
}

/// Lattice value in [-1, 1].
inline float cellValue(int x, int y, int z, uint32_t seed) {
  return float(hashCell(x, y, z, seed) >> 8) * (2.0f / 16777216.0f) - 1.0f;
}

/// Smoothly interpolated 3D value noise in [-1, 1] with unit lattice spacing.
float valueNoise(float x, float y, float z, uint32_t seed) {
  const float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const int ix = int(fx), iy = int(fy), iz = int(fz);
  float tx = x - fx, ty = y - fy, tz = z - fz;
  tx = tx * tx * (3 - 2 * tx);  // smoothstep: no creases at lattice planes
  ty = ty * ty * (3 - 2 * ty);
  tz = tz * tz * (3 - 2 * tz);
  auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
  const float c00 = lerp(cellValue(ix, iy, iz, seed), cellValue(ix + 1, iy, iz, seed), tx);
  const float c10 = lerp(cellValue(ix, iy + 1, iz, seed), cellValue(ix + 1, iy + 1, iz, seed), tx);
  const float c01 = lerp(cellValue(ix, iy, iz + 1, seed), cellValue(ix + 1, iy, iz + 1, seed), tx);
  const float c11 =
      lerp(cellValue(ix, iy + 1, iz + 1, seed), cellValue(ix + 1, iy + 1, iz + 1, seed), tx);
  return lerp(lerp(c00, c10, ty), lerp(c01, c11, ty), tz);
}

/// Three octaves of value noise, roughly in [-1, 1] (rarely beyond ±0.8).
float fbm(const Eigen::Vector3f& q, uint32_t seed) {
  return 0.57f * valueNoise(q.x(), q.y(), q.z(), seed) +
         0.29f * valueNoise(2.03f * q.x(), 2.03f * q.y(), 2.03f * q.z(), seed + 1) +
         0.14f * valueNoise(4.01f * q.x(), 4.01f * q.y(), 4.01f * q.z(), seed + 2);
}

/// Wood: growth rings as stripes across a seed-dependent oblique axis (so that every face of
/// an axis-aligned box shows grain), bent by low-frequency noise, on planks of varying tone.
float woodPattern(const Eigen::Vector3f& p, float scale, uint32_t seed) {
  static const Eigen::Vector3f kAxes[4] = {Eigen::Vector3f(0.2f, 1.0f, 0.6f).normalized(),
                                           Eigen::Vector3f(1.0f, 0.25f, 0.55f).normalized(),
                                           Eigen::Vector3f(0.3f, 0.9f, -0.7f).normalized(),
                                           Eigen::Vector3f(0.95f, -0.3f, 0.6f).normalized()};
  const Eigen::Vector3f& axis = kAxes[seed & 3];
  const Eigen::Vector3f q = p / scale;
  const float a = axis.dot(q);
  const float bend = 1.5f * valueNoise(0.15f * q.x(), 0.15f * q.y(), 0.15f * q.z(), seed + 7);
  const float rings = std::sin(6.2831853f * (a + bend));
  const int plank = int(std::floor(a / 6.0f));  // planks ~6 grain periods wide
  const float tone = cellValue(plank, 0, 0, seed + 11);
  const float fine = valueNoise(3.0f * q.x(), 3.0f * q.y(), 3.0f * q.z(), seed + 13);
  float v = 0.5f * rings + 0.3f * tone + 0.2f * fine;
  const float seam = a / 6.0f - float(plank);  // darker seam at plank joints
  if (seam < 0.015f || seam > 0.985f) v = -1.0f;
  return v;
}

/// Square tiles of size `scale` in x and y with dark grout and a tone per tile.
float tilePattern(const Eigen::Vector3f& p, float scale, uint32_t seed) {
  const float u = p.x() / scale, v = p.y() / scale;
  const float fu = u - std::floor(u), fv = v - std::floor(v);
  constexpr float kGrout = 0.03f;
  if (fu < kGrout || fv < kGrout) return -1.0f;
  const float tone = cellValue(int(std::floor(u)), int(std::floor(v)), 0, seed);
  const Eigen::Vector3f q = p * (8.0f / scale);
  return 0.45f * tone + 0.35f * fbm(q, seed + 3);
}

}  // namespace

float Material::reflectance(const Eigen::Vector3f& p_world) const {
  if (texture_contrast <= 0) return std::clamp(albedo, 0.0f, 1.0f);
  const float scale = std::max(texture_scale_m, 1e-4f);
  float v = 0;  // pattern value, roughly in [-1, 1]
  switch (pattern) {
    case Pattern::kNoise:
      v = 1.4f * fbm(p_world / scale, seed);
      break;
    case Pattern::kWood:
      v = woodPattern(p_world, scale, seed);
      break;
    case Pattern::kTiles:
      v = tilePattern(p_world, scale, seed);
      break;
  }
  return std::clamp(albedo * (1.0f + texture_contrast * v), 0.0f, 1.0f);
}

bool Solid::contains(const Eigen::Vector3f& p) const {
  const Eigen::Vector3f d = p - centre;
  if (std::abs(d.z()) > half_extent.z()) return false;
  if (shape == Shape::kCylinder) {
    return d.x() * d.x() + d.y() * d.y() <= half_extent.x() * half_extent.x();
  }
  const float c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const float lx = c * d.x() + s * d.y();  // rotate by −yaw into the box frame
  const float ly = -s * d.x() + c * d.y();
  return std::abs(lx) <= half_extent.x() && std::abs(ly) <= half_extent.y();
}

bool Scene::inAir(const Eigen::Vector3f& p) const {
  if (!(p.z() > floor_z_m && p.z() < floor_z_m + height_m)) return false;
  for (const Eigen::Vector4f& r : footprint) {
    if (p.x() > r[0] && p.x() < r[2] && p.y() > r[1] && p.y() < r[3]) return true;
  }
  return false;
}

Eigen::Vector3f Scene::boundsMin() const {
  if (mesh.vertices.empty()) return Eigen::Vector3f::Zero();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  for (const Eigen::Vector3f& v : mesh.vertices) lo = lo.cwiseMin(v);
  return lo;
}

Eigen::Vector3f Scene::boundsMax() const {
  if (mesh.vertices.empty()) return Eigen::Vector3f::Zero();
  Eigen::Vector3f hi = Eigen::Vector3f::Constant(std::numeric_limits<float>::lowest());
  for (const Eigen::Vector3f& v : mesh.vertices) hi = hi.cwiseMax(v);
  return hi;
}

void addSolidToMesh(Scene& scene, const Solid& solid, int cylinder_segments) {
  core::TriangleMesh& mesh = scene.mesh;
  const int base = int(mesh.vertices.size());
  const size_t first_triangle = mesh.triangles.size();
  const float c = std::cos(solid.yaw_rad), s = std::sin(solid.yaw_rad);
  auto toWorld = [&](float x, float y, float z) {
    return Eigen::Vector3f(solid.centre.x() + c * x - s * y, solid.centre.y() + s * x + c * y,
                           solid.centre.z() + z);
  };
  const Eigen::Vector3f& h = solid.half_extent;
  if (solid.shape == Solid::Shape::kBox) {
    // Corner i has local signs (bit0: x, bit1: y, bit2: z).
    for (int i = 0; i < 8; ++i) {
      mesh.vertices.push_back(
          toWorld((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z()));
    }
    // Faces as quads, counter-clockwise seen from outside.
    static const int kQuads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : kQuads) {
      mesh.triangles.emplace_back(base + q[0], base + q[1], base + q[2]);
      mesh.triangles.emplace_back(base + q[0], base + q[2], base + q[3]);
    }
  } else {
    const int n = std::max(3, cylinder_segments);
    const float r = h.x();
    for (int i = 0; i < n; ++i) {
      const float a = 6.2831853f * float(i) / float(n);
      mesh.vertices.push_back(toWorld(r * std::cos(a), r * std::sin(a), -h.z()));
      mesh.vertices.push_back(toWorld(r * std::cos(a), r * std::sin(a), h.z()));
    }
    const int bottom_centre = int(mesh.vertices.size()) - base;
    mesh.vertices.push_back(toWorld(0, 0, -h.z()));
    mesh.vertices.push_back(toWorld(0, 0, h.z()));
    for (int i = 0; i < n; ++i) {
      const int b0 = base + 2 * i, t0 = b0 + 1;
      const int b1 = base + 2 * ((i + 1) % n), t1 = b1 + 1;
      mesh.triangles.emplace_back(b0, b1, t1);
      mesh.triangles.emplace_back(b0, t1, t0);
      mesh.triangles.emplace_back(base + bottom_centre, b1, b0);
      mesh.triangles.emplace_back(base + bottom_centre + 1, t0, t1);
    }
  }
  const size_t added = mesh.triangles.size() - first_triangle;
  scene.triangle_label.insert(scene.triangle_label.end(), added, uint8_t(solid.label));
  scene.triangle_material.insert(scene.triangle_material.end(), added, uint16_t(solid.material));
}

Scene generateRoom(uint64_t seed, const SceneOptions& options) {
  Scene scene = internal::buildRoomSolids(seed, options);
  for (const Solid& solid : scene.solids) addSolidToMesh(scene, solid);
  return scene;
}

namespace {

/// Moves every part of a scene by `offset` (world metres).
void translate(Scene* scene, const Eigen::Vector3f& offset) {
  for (Solid& s : scene->solids) s.centre += offset;
  for (Eigen::Vector3f& v : scene->mesh.vertices) v += offset;
  for (Eigen::Vector4f& r : scene->footprint) r += Eigen::Vector4f(offset.x(), offset.y(), offset.x(), offset.y());
}

/// Appends `room` to `floor`, its materials after the floor's.
void append(const Scene& room, Scene* floor) {
  const int material_offset = static_cast<int>(floor->materials.size());
  floor->materials.insert(floor->materials.end(), room.materials.begin(), room.materials.end());
  for (Solid s : room.solids) {
    s.material += material_offset;
    floor->solids.push_back(s);
  }
  const int vertex_offset = static_cast<int>(floor->mesh.vertices.size());
  floor->mesh.vertices.insert(floor->mesh.vertices.end(), room.mesh.vertices.begin(), room.mesh.vertices.end());
  for (const Eigen::Vector3i& t : room.mesh.triangles) floor->mesh.triangles.push_back(t.array() + vertex_offset);
  floor->triangle_label.insert(floor->triangle_label.end(), room.triangle_label.begin(), room.triangle_label.end());
  for (uint16_t m : room.triangle_material) floor->triangle_material.push_back(static_cast<uint16_t>(m + material_offset));
  floor->footprint.insert(floor->footprint.end(), room.footprint.begin(), room.footprint.end());
}

}  // namespace

Scene generateFloor(uint64_t seed, int rows, int cols, const SceneOptions& options, std::vector<Scene>* rooms) {
  if (rows < 1 || cols < 1) throw std::invalid_argument("generateFloor: need at least one room per side");
  SceneOptions room_options = options;
  room_options.min_height_m = room_options.max_height_m = 0.5 * (options.min_height_m + options.max_height_m);
  const float pitch = static_cast<float>(options.max_side_m + 0.5);
  Scene floor;
  floor.seed = seed;
  floor.height_m = static_cast<float>(room_options.min_height_m);
  if (rooms) rooms->clear();
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      Scene room = generateRoom(seed * 7919ull + static_cast<uint64_t>(r * cols + c) + 1, room_options);
      translate(&room, Eigen::Vector3f(pitch * c, pitch * r, 0));
      if (floor.classes.empty()) floor.classes = room.classes;
      append(room, &floor);
      if (rooms) rooms->push_back(std::move(room));
    }
  return floor;
}

}  // namespace semfuse::sim
