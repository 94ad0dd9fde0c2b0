// Stage 1 of the room generator: footprint, floor, ceiling, and walls with door and window
// openings (docs/method.md §8). Everything is built in a canonical frame, the room's bounding box
// being [0, w] x [0, d] with the L-shape's notch (if any) at the (+x, +y) corner; the generator
// mirrors the finished room afterwards.

#include <algorithm>

#include "sim/internal/room_layout.h"
#include "sim/internal/room_materials.h"

namespace semfuse::sim::internal {

namespace {

constexpr int kCeilingLabel = 0, kFloorLabel = 1, kWallLabel = 2, kWindowLabel = 3;

/// An axis-aligned structure box from world corner to corner.
Solid structureBox(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, int label, int material,
                   bool structure = true) {
  Solid s;
  s.shape = Solid::Shape::kBox;
  s.centre = 0.5f * (lo + hi);
  s.half_extent = 0.5f * (hi - lo).cwiseAbs();
  s.label = label;
  s.material = material;
  s.structure = structure;
  return s;
}

struct Opening {
  float s0, s1;  ///< along the wall edge
  float z0, z1;  ///< bottom and top
  bool door;
};

/// A box in a wall's own coordinates: along the edge [s0, s1], outward offset [o0, o1] from the
/// room's boundary, height [z0, z1].
Solid wallBox(const WallEdge& e, float s0, float s1, float o0, float o1, float z0, float z1,
              int label, int material, bool structure) {
  const Eigen::Vector2f a = e.start + s0 * e.dir + o0 * e.outward();
  const Eigen::Vector2f b = e.start + s1 * e.dir + o1 * e.outward();
  return structureBox({std::min(a.x(), b.x()), std::min(a.y(), b.y()), z0},
                      {std::max(a.x(), b.x()), std::max(a.y(), b.y()), z1}, label, material,
                      structure);
}

/// Frame bars and glass panes of a window filling an opening, set into the middle of the wall
/// so that the reveal around it stays visible. Windows are not `structure`: they are thin,
/// observable surfaces whose every voxel is labelled.
void addWindow(const WallEdge& e, const Opening& w, float wall_t, int frame_mat, int glass_mat,
               SceneRng& rng, std::vector<Solid>* out) {
  const float fw = rng.uniformf(0.04, 0.07);        // frame bar width
  const float fd = std::min(0.06f, 0.6f * wall_t);  // frame depth
  const float gd = 0.015f;                          // glass thickness
  const float mid = 0.5f * wall_t;
  auto frame = [&](float s0, float s1, float z0, float z1) {
    out->push_back(
        wallBox(e, s0, s1, mid - fd / 2, mid + fd / 2, z0, z1, kWindowLabel, frame_mat, false));
  };
  frame(w.s0, w.s1, w.z0, w.z0 + fw);
  frame(w.s0, w.s1, w.z1 - fw, w.z1);
  frame(w.s0, w.s0 + fw, w.z0 + fw, w.z1 - fw);
  frame(w.s1 - fw, w.s1, w.z0 + fw, w.z1 - fw);
  std::vector<std::pair<float, float>> panes = {{w.s0 + fw, w.s1 - fw}};
  if (w.s1 - w.s0 > 1.1f) {  // a mullion splits wide windows
    const float m = 0.5f * (w.s0 + w.s1);
    frame(m - fw / 2, m + fw / 2, w.z0 + fw, w.z1 - fw);
    panes = {{w.s0 + fw, m - fw / 2}, {m + fw / 2, w.s1 - fw}};
  }
  for (const auto& [s0, s1] : panes) {
    out->push_back(wallBox(e, s0, s1, mid - gd / 2, mid + gd / 2, w.z0 + fw, w.z1 - fw,
                           kWindowLabel, glass_mat, false));
  }
}

/// Tries to put an opening of `width` on some wall, at least 0.3 m from the wall's ends and
/// from other openings.
bool placeOpening(const RoomLayout& layout, float width, float z0, float z1, bool door,
                  SceneRng& rng, std::vector<std::vector<Opening>>* openings) {
  constexpr float kMargin = 0.3f;
  std::vector<double> weights;
  for (const WallEdge& e : layout.edges) {
    weights.push_back(e.length >= width + 2 * kMargin ? e.length : 0.0);
  }
  if (*std::max_element(weights.begin(), weights.end()) <= 0) return false;
  for (int attempt = 0; attempt < 30; ++attempt) {
    const int i = rng.weighted(weights);
    const WallEdge& e = layout.edges[i];
    const float s0 = rng.uniformf(kMargin, e.length - kMargin - width);
    const float s1 = s0 + width;
    bool clear = true;
    for (const Opening& o : (*openings)[i]) {
      clear = clear && (s1 + kMargin <= o.s0 || s0 >= o.s1 + kMargin);
    }
    if (!clear) continue;
    (*openings)[i].push_back({s0, s1, z0, z1, door});
    return true;
  }
  return false;
}

}  // namespace

void buildStructure(const SceneOptions& options, SceneRng& rng, Scene* scene, RoomLayout* layout,
                    std::vector<Solid>* structure) {
  const float w = rng.uniformf(options.min_side_m, options.max_side_m);
  const float d = rng.uniformf(options.min_side_m, options.max_side_m);
  const float h = rng.uniformf(options.min_height_m, options.max_height_m);
  const float t = rng.uniformf(0.1, 0.2);
  const float floor_t = rng.uniformf(0.1, 0.2), ceiling_t = rng.uniformf(0.1, 0.2);
  layout->width_m = w;
  layout->depth_m = d;
  layout->height_m = h;
  layout->wall_thickness_m = t;

  // Footprint: a rectangle, or an L whose arms are at least 1.5 m wide and whose notch is at
  // least 1 m in each direction.
  const bool l_shape = rng.chance(options.l_shape_probability) && w >= 2.5f && d >= 2.5f;
  std::vector<Eigen::Vector4f> floor_rects;  // disjoint, grown under the walls
  if (l_shape) {
    const float x_arm = std::clamp(w * rng.uniformf(0.45, 0.7), 1.5f, w - 1.0f);
    const float y_arm = std::clamp(d * rng.uniformf(0.45, 0.7), 1.5f, d - 1.0f);
    layout->footprint = {{0, 0, w, y_arm}, {0, 0, x_arm, d}};
    layout->polygon = {{0, 0}, {w, 0}, {w, y_arm}, {x_arm, y_arm}, {x_arm, d}, {0, d}};
    floor_rects = {{-t, -t, w + t, y_arm + t}, {-t, y_arm + t, x_arm + t, d + t}};
    KeepOut notch;
    notch.rect.centre = {0.5f * (x_arm + w), 0.5f * (y_arm + d)};
    notch.rect.half = {0.5f * (w - x_arm), 0.5f * (d - y_arm)};
    layout->keep_out.push_back(notch);
  } else {
    layout->footprint = {{0, 0, w, d}};
    layout->polygon = {{0, 0}, {w, 0}, {w, d}, {0, d}};
    floor_rects = {{-t, -t, w + t, d + t}};
  }
  const int n = int(layout->polygon.size());
  for (int i = 0; i < n; ++i) {
    WallEdge e;
    e.start = layout->polygon[i];
    const Eigen::Vector2f delta = layout->polygon[(i + 1) % n] - e.start;
    e.length = delta.norm();
    e.dir = delta / e.length;
    layout->edges.push_back(e);
  }

  const int wall_mat = addMaterial(scene, MaterialKind::kPaint, rng);
  const int accent_mat = rng.chance(0.3) ? addMaterial(scene, MaterialKind::kPaint, rng) : wall_mat;
  const int accent_wall = rng.integer(0, n - 1);
  const int ceiling_mat = addMaterial(scene, MaterialKind::kCeiling, rng);
  const double floor_kind = rng.uniform();
  const int floor_mat = addMaterial(scene,
                                    floor_kind < 0.5   ? MaterialKind::kFloorWood
                                    : floor_kind < 0.8 ? MaterialKind::kFloorTile
                                                       : MaterialKind::kCarpet,
                                    rng);
  const int frame_mat =
      addMaterial(scene, rng.chance(0.6) ? MaterialKind::kLacquer : MaterialKind::kWood, rng);
  const int glass_mat = addMaterial(scene, MaterialKind::kGlass, rng);

  for (const Eigen::Vector4f& r : floor_rects) {
    structure->push_back(
        structureBox({r[0], r[1], -floor_t}, {r[2], r[3], 0}, kFloorLabel, floor_mat));
    structure->push_back(
        structureBox({r[0], r[1], h}, {r[2], r[3], h + ceiling_t}, kCeilingLabel, ceiling_mat));
  }

  // Openings: usually one door, sometimes two; one to three windows.
  std::vector<std::vector<Opening>> openings(n);
  const int doors = rng.chance(0.92) ? (rng.chance(0.15) ? 2 : 1) : 0;
  for (int i = 0; i < doors; ++i) {
    const float door_h = std::min(rng.uniformf(2.0, 2.15), h - 0.2f);
    placeOpening(*layout, rng.uniformf(0.8, 1.0), 0.0f, door_h, true, rng, &openings);
  }
  const int windows = rng.integer(1, 3);
  for (int i = 0; i < windows; ++i) {
    const float sill = rng.uniformf(0.6, 1.0);
    const float top = std::min(rng.uniformf(1.9, 2.3), h - 0.2f);
    placeOpening(*layout, rng.uniformf(0.6, 2.0), sill, top, false, rng, &openings);
  }

  // Walls: each edge is a slab outside the air, extended by the thickness at convex corners to
  // close them; at the L's reflex corner the two slabs already meet.
  for (int i = 0; i < n; ++i) {
    const WallEdge& e = layout->edges[i];
    auto convex = [&](const WallEdge& a, const WallEdge& b) {
      return a.dir.x() * b.dir.y() - a.dir.y() * b.dir.x() > 0;
    };
    const float ext0 = convex(layout->edges[(i + n - 1) % n], e) ? t : 0.0f;
    const float ext1 = convex(e, layout->edges[(i + 1) % n]) ? t : 0.0f;
    const int mat = i == accent_wall ? accent_mat : wall_mat;
    std::vector<Opening>& ops = openings[i];
    std::sort(ops.begin(), ops.end(),
              [](const Opening& a, const Opening& b) { return a.s0 < b.s0; });
    float s = -ext0;
    for (const Opening& o : ops) {
      structure->push_back(wallBox(e, s, o.s0, 0, t, 0, h, kWallLabel, mat, true));
      if (o.z0 > 0)
        structure->push_back(wallBox(e, o.s0, o.s1, 0, t, 0, o.z0, kWallLabel, mat, true));
      structure->push_back(wallBox(e, o.s0, o.s1, 0, t, o.z1, h, kWallLabel, mat, true));
      s = o.s1;
      // Furniture keeps doorways free, and keeps items taller than the sill from windows.
      KeepOut k;
      k.rect.yaw = e.facingYaw();
      const float depth = o.door ? 1.0f : 0.5f, extra = o.door ? 0.15f : 0.0f;
      k.rect.centre = e.at(0.5f * (o.s0 + o.s1), 0.5f * depth);
      k.rect.half = {0.5f * (o.s1 - o.s0) + extra, 0.5f * depth};
      k.min_height_m = o.door ? 0.0f : o.z0 - 0.02f;
      layout->keep_out.push_back(k);
      if (!o.door) addWindow(e, o, t, frame_mat, glass_mat, rng, structure);
    }
    structure->push_back(wallBox(e, s, e.length + ext1, 0, t, 0, h, kWallLabel, mat, true));
  }
}

}  // namespace semfuse::sim::internal
